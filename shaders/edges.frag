#version 450 core
// Edge mask from the geometry pass. A covered pixel p is an edge pixel where a 4-neighbour q is
//  - background or another part (silhouette / occlusion boundary between parts),
//  - off p's surface: q's point lies farther than a few pixel footprints from p's tangent plane,
//    or p's from q's (an occlusion within one part; measured perpendicular to the surfaces, so
//    that a smooth surface seen at grazing angles is not mistaken for an edge),
//  - across a crease: the normals turn by more than the crease angle (marked on one side only).
layout(binding = 0) uniform usampler2D u_part_id;
layout(binding = 1) uniform sampler2D u_normal_depth;  // xyz: unit normal, w: camera z (mm)
// OpenCV pixel (u, v, 1) -> camera point: K^-1 (times z) for a pinhole camera; for a telecentric
// one it gives (x, y, 0) and z is added.
uniform mat3 u_cam_from_pixel;
uniform bool u_telecentric;
// Gap (mm) counted as an occlusion: u_gap_scale * z for a pinhole camera, u_gap_scale alone for a
// telecentric one (a few pixel footprints either way).
uniform float u_gap_scale;
uniform float u_cos_crease;

layout(location = 0) out vec4 out_edge;

vec3 cam_point(ivec2 p, float z) {
  vec3 r = u_cam_from_pixel * vec3(float(p.x), float(p.y), 1.0);
  return u_telecentric ? vec3(r.xy, z) : r * z;
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 size = textureSize(u_part_id, 0);
  uint id = texelFetch(u_part_id, p, 0).r;
  float edge = 0.0;
  if (id != 0u) {
    vec4 nz = texelFetch(u_normal_depth, p, 0);
    float z = nz.w;
    vec3 xp = cam_point(p, z);
    vec3 n = nz.xyz;
    float gap = u_telecentric ? u_gap_scale : u_gap_scale * z;
    const ivec2 offsets[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int k = 0; k < 4; ++k) {
      ivec2 q = p + offsets[k];
      if (q.x < 0 || q.y < 0 || q.x >= size.x || q.y >= size.y) continue;
      if (texelFetch(u_part_id, q, 0).r != id) {
        edge = 1.0;
        break;
      }
      vec4 nzq = texelFetch(u_normal_depth, q, 0);
      vec3 xq = cam_point(q, nzq.w);
      vec3 nq = nzq.xyz;
      // Only the nearer side of an occlusion is marked: q must lie behind p.
      if (xq.z > xp.z && max(abs(dot(n, xq - xp)), abs(dot(nq, xp - xq))) > gap) {
        edge = 1.0;
        break;
      }
      // Creases: only towards +u / +v so a crease gives a one-pixel line.
      if ((k == 0 || k == 2) && dot(n, nq) < u_cos_crease) {
        edge = 1.0;
        break;
      }
    }
  }
  out_edge = vec4(edge, edge, edge, 1.0);
}
