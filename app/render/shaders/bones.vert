#version 330
// Bones as cylinder impostors: one camera-facing quad per bone, shaded across its width
// in the fragment shader (two triangles a bone instead of a mesh).
uniform mat4 u_view;
uniform mat4 u_projection;

in vec2 in_corner;   // (along 0..1, across -1..1)
in vec3 i_a;
in vec3 i_b;
in float i_radius;
in vec3 i_color;
in float i_lift;     // depth moved this much towards the eye (the later of coinciding figures wins)

out vec3 v_color;
out float v_across;
out float v_view_z;
out float v_radius;
out float v_lift;

void main() {
    vec3 a = (u_view * vec4(i_a, 1.0)).xyz;
    vec3 b = (u_view * vec4(i_b, 1.0)).xyz;
    vec3 p = mix(a, b, in_corner.x);
    vec3 axis = b - a;
    vec3 side = cross(axis, -p);
    float len = length(side);
    side = len > 1e-9 ? side / len : vec3(1.0, 0.0, 0.0);
    p += side * i_radius * in_corner.y;
    gl_Position = u_projection * vec4(p, 1.0);
    v_color = i_color;
    v_across = in_corner.y;
    v_view_z = p.z;
    v_radius = i_radius;
    v_lift = i_lift;
}
