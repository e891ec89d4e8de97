#version 330
// A head light and a little sky light: enough to read the shape of limbs.
uniform vec3 u_eye;

in vec3 v_normal;
in vec3 v_color;
in vec3 v_world;

out vec4 f_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 l = normalize(u_eye - v_world);
    float diffuse = abs(dot(n, l));
    float sky = 0.5 + 0.5 * n.y;
    f_color = vec4(v_color * (0.30 + 0.60 * diffuse + 0.15 * sky), 1.0);
}
