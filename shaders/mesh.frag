#version 450 core
// Writes every render output at once: shaded colour, metric depth (camera z, mm), part id and
// the camera-frame normal (for crease edges).
in vec3 v_position_cam;
in vec3 v_normal_cam;

const int kMaxLights = 8;
uniform int u_light_count;
uniform vec3 u_light_dir_cam[kMaxLights];  // direction the light travels, camera frame
uniform vec3 u_light_color[kMaxLights];
uniform vec3 u_ambient;
uniform vec3 u_base_color;
uniform float u_specular;
uniform float u_shininess;
uniform uint u_part_id;
uniform bool u_telecentric;

layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_depth_mm;
layout(location = 2) out uint out_part_id;
layout(location = 3) out vec4 out_normal;

void main() {
  vec3 n = normalize(v_normal_cam);
  // Viewing direction: from the surface to the eye (parallel rays for a telecentric camera).
  vec3 to_eye = u_telecentric ? vec3(0.0, 0.0, -1.0) : normalize(-v_position_cam);
  // Two-sided: a back face seen through an open mesh is lit like its front.
  if (dot(n, to_eye) < 0.0) n = -n;
  vec3 color = u_ambient * u_base_color;
  for (int i = 0; i < u_light_count; ++i) {
    vec3 to_light = -normalize(u_light_dir_cam[i]);
    float diffuse = max(dot(n, to_light), 0.0);
    vec3 h = normalize(to_light + to_eye);
    float spec = diffuse > 0.0 ? pow(max(dot(n, h), 0.0), u_shininess) : 0.0;
    color += u_light_color[i] * (diffuse * u_base_color + u_specular * spec);
  }
  out_color = vec4(clamp(color, 0.0, 1.0), 1.0);
  out_depth_mm = v_position_cam.z;
  out_part_id = u_part_id;
  out_normal = vec4(n, 1.0);
}
