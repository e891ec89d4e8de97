#version 330
uniform vec2 u_depth;  // projection[2][2], projection[3][2]: view z to clip z

in vec3 v_color;
in float v_view_z;
in float v_radius;
in float v_lift;

out vec4 f_color;

void main() {
    vec2 p = gl_PointCoord * 2.0 - 1.0;
    float r2 = dot(p, p);
    if (r2 > 1.0) discard;
    vec3 n = vec3(p.x, -p.y, sqrt(1.0 - r2));
    float z = v_view_z + n.z * v_radius + v_lift;  // the sphere's surface, towards the eye
    float clip_z = u_depth.x * z + u_depth.y;
    gl_FragDepth = 0.5 * (clip_z / -z) + 0.5;
    float sky = 0.5 + 0.5 * n.y;
    f_color = vec4(v_color * (0.30 + 0.60 * n.z + 0.15 * sky), 1.0);
}
