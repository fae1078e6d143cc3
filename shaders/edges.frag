#version 450 core
// Edge mask from the geometry pass: a covered pixel is an edge pixel where a 4-neighbour is
// background, another part, noticeably farther (a silhouette within one part), or where the
// surface normal turns by more than the crease angle (marked on one side only).
layout(binding = 0) uniform usampler2D u_part_id;
layout(binding = 1) uniform sampler2D u_depth_mm;
layout(binding = 2) uniform sampler2D u_normal;
// Depth step (mm) counted as a silhouette: u_depth_jump_scale * z for a pinhole camera (a few
// pixel footprints), u_depth_jump_scale alone for a telecentric one.
uniform float u_depth_jump_scale;
uniform bool u_telecentric;
uniform float u_cos_crease;

layout(location = 0) out vec4 out_edge;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 size = textureSize(u_part_id, 0);
  uint id = texelFetch(u_part_id, p, 0).r;
  float edge = 0.0;
  if (id != 0u) {
    float z = texelFetch(u_depth_mm, p, 0).r;
    float jump = u_telecentric ? u_depth_jump_scale : u_depth_jump_scale * z;
    vec3 n = texelFetch(u_normal, p, 0).xyz;
    const ivec2 offsets[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int k = 0; k < 4; ++k) {
      ivec2 q = p + offsets[k];
      if (q.x < 0 || q.y < 0 || q.x >= size.x || q.y >= size.y) continue;
      uint qid = texelFetch(u_part_id, q, 0).r;
      float qz = texelFetch(u_depth_mm, q, 0).r;
      if (qid != id || qz - z > jump) {
        edge = 1.0;
        break;
      }
      // Creases: only towards +x / +y so a crease gives a one-pixel line.
      if (k == 0 || k == 2) {
        vec3 qn = texelFetch(u_normal, q, 0).xyz;
        if (dot(n, qn) < u_cos_crease) {
          edge = 1.0;
          break;
        }
      }
    }
  }
  out_edge = vec4(edge, edge, edge, 1.0);
}
