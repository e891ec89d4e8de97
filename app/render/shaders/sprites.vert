#version 330
// Joints as sphere impostors: one point each, shaded as a sphere in the fragment shader
// (a software rasteriser sets up one point far faster than a mesh of triangles).
uniform mat4 u_view;
uniform mat4 u_projection;
uniform float u_pixels_per_unit;  // viewport height / (2 tan(fov / 2))

in vec3 in_center;
in float in_radius;
in vec3 in_color;
in float in_lift;  // depth moved this much towards the eye (the later of coinciding figures wins)

out vec3 v_color;
out float v_view_z;
out float v_radius;
out float v_lift;

void main() {
    vec4 view = u_view * vec4(in_center, 1.0);
    gl_Position = u_projection * view;
    gl_PointSize = max(2.0 * in_radius * u_pixels_per_unit / max(-view.z, 1e-3), 1.0);
    v_color = in_color;
    v_view_z = view.z;
    v_radius = in_radius;
    v_lift = in_lift;
}
