#version 330
uniform vec2 u_depth;  // projection[2][2], projection[3][2]: view z to clip z

in vec3 v_color;
in float v_across;
in float v_view_z;
in float v_radius;
in float v_lift;

out vec4 f_color;

void main() {
    float facing = sqrt(max(1.0 - v_across * v_across, 0.0));
    float z = v_view_z + facing * v_radius + v_lift;  // the cylinder's surface, towards the eye
    gl_FragDepth = 0.5 * ((u_depth.x * z + u_depth.y) / -z) + 0.5;
    f_color = vec4(v_color * (0.30 + 0.60 * facing + 0.10 * (1.0 - abs(v_across))), 1.0);
}
