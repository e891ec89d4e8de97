#version 330
// Spheres (joints) and cylinders (bones) from one unit mesh each, placed per instance.
uniform mat4 u_view_projection;
uniform int u_cylinder;

in vec3 in_position;
in vec3 in_normal;
in vec3 i_a;       // sphere centre, or the bone's start
in vec3 i_b;       // the bone's end (cylinders only)
in float i_radius;
in vec3 i_color;

out vec3 v_normal;
out vec3 v_color;
out vec3 v_world;

void main() {
    vec3 p;
    vec3 n;
    if (u_cylinder == 1) {
        vec3 axis = i_b - i_a;
        float len = length(axis);
        vec3 w = len > 1e-6 ? axis / len : vec3(0.0, 1.0, 0.0);
        vec3 t = abs(w.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
        vec3 u = normalize(cross(t, w));
        vec3 v = cross(w, u);
        p = i_a + w * (in_position.z * len) + (u * in_position.x + v * in_position.y) * i_radius;
        n = u * in_normal.x + v * in_normal.y;
    } else {
        p = i_a + in_position * i_radius;
        n = in_normal;
    }
    v_normal = n;
    v_color = i_color;
    v_world = p;
    gl_Position = u_view_projection * vec4(p, 1.0);
}
