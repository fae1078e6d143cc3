#version 450 core
// Writes every render output at once: shaded colour, metric depth (camera z, mm), part id and
// the camera-frame normal with the depth again (for the edge pass).
in vec3 v_position_cam;
in vec3 v_normal_cam;

const int kMaxLights = 4;  // a constant loop bound lets the compiler unroll (llvmpipe)
uniform vec3 u_light_dir_cam[kMaxLights];  // unit direction the light travels, camera frame
uniform vec3 u_light_color[kMaxLights];  // zero for unused lights
uniform vec3 u_ambient;
uniform vec3 u_base_color;
uniform float u_specular;
uniform uint u_part_id;
uniform bool u_telecentric;

layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_depth_mm;
layout(location = 2) out uint out_part_id;
layout(location = 3) out vec4 out_normal_depth;  // for the edge pass: one fetch per pixel

void main() {
  vec3 n = normalize(v_normal_cam);
  // Viewing direction: from the surface to the eye (parallel rays for a telecentric camera).
  vec3 to_eye = u_telecentric ? vec3(0.0, 0.0, -1.0) : normalize(-v_position_cam);
  // Two-sided: a back face seen through an open mesh is lit like its front.
  if (dot(n, to_eye) < 0.0) n = -n;
  vec3 color = u_ambient * u_base_color;
  for (int i = 0; i < kMaxLights; ++i) {
    vec3 to_light = -u_light_dir_cam[i];
    float diffuse = max(dot(n, to_light), 0.0);
    vec3 h = normalize(to_light + to_eye);
    // Blinn-Phong with shininess 32 by repeated squaring: pow() is costly on a CPU rasteriser.
    float s = max(dot(n, h), 0.0);
    s *= s; s *= s; s *= s; s *= s; s *= s;
    float spec = diffuse > 0.0 ? s : 0.0;
    color += u_light_color[i] * (diffuse * u_base_color + u_specular * spec);
  }
  out_color = vec4(clamp(color, 0.0, 1.0), 1.0);
  out_depth_mm = v_position_cam.z;
  out_part_id = u_part_id;
  out_normal_depth = vec4(n, v_position_cam.z);
}
