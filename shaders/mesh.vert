#version 450 core
// Model vertices to clip space through a camera built from K (see render/projection.h):
// positions are taken to the OpenCV camera frame (x right, y down, z forward, mm) first.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

uniform mat4 u_cam_from_model;
uniform mat3 u_normal_cam_from_model;
uniform mat4 u_clip_from_cam;

out vec3 v_position_cam;
out vec3 v_normal_cam;

void main() {
  vec4 p = u_cam_from_model * vec4(in_position, 1.0);
  v_position_cam = p.xyz;
  v_normal_cam = u_normal_cam_from_model * in_normal;
  gl_Position = u_clip_from_cam * p;
}
