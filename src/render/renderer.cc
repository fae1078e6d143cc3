#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/gl.h"
#include "render/gl_program.h"
#include "render/projection.h"

namespace loupe {
namespace {

struct GpuPart {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei index_count = 0;
};

struct GpuModel {
  std::shared_ptr<const Model> keep_alive;  // so the cache key's address is never reused
  std::vector<GpuPart> parts;
};

GpuPart upload_part(const Part& part) {
  GpuPart gpu;
  std::vector<float> interleaved;
  interleaved.reserve(part.positions.size() * 6);
  for (std::size_t i = 0; i < part.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) interleaved.push_back(part.positions[i][k]);
    for (int k = 0; k < 3; ++k) interleaved.push_back(part.normals[i][k]);
  }
  glGenVertexArrays(1, &gpu.vao);
  glBindVertexArray(gpu.vao);
  glGenBuffers(1, &gpu.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, gpu.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glGenBuffers(1, &gpu.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(part.indices.size() * sizeof(std::uint32_t)),
               part.indices.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  gpu.index_count = static_cast<GLsizei>(part.indices.size());
  gl_check("uploading a mesh");
  return gpu;
}

void free_part(GpuPart& gpu) {
  glDeleteBuffers(1, &gpu.vbo);
  glDeleteBuffers(1, &gpu.ebo);
  glDeleteVertexArrays(1, &gpu.vao);
}

Eigen::Matrix4f to_float(const Eigen::Matrix4d& m) { return m.cast<float>(); }

// Saves the GL state the renderer changes and restores it on scope exit, so that a caller's
// state (the GUI's, say) survives a render.
class GlStateGuard {
 public:
  GlStateGuard() {
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw_fbo_);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fbo_);
    glGetIntegerv(GL_VIEWPORT, viewport_);
    glGetIntegerv(GL_CURRENT_PROGRAM, &program_);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vao_);
    depth_test_ = glIsEnabled(GL_DEPTH_TEST);
    cull_face_ = glIsEnabled(GL_CULL_FACE);
    blend_ = glIsEnabled(GL_BLEND);
    scissor_ = glIsEnabled(GL_SCISSOR_TEST);
  }
  ~GlStateGuard() {
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw_fbo_));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read_fbo_));
    glViewport(viewport_[0], viewport_[1], viewport_[2], viewport_[3]);
    glUseProgram(static_cast<GLuint>(program_));
    glBindVertexArray(static_cast<GLuint>(vao_));
    set(GL_DEPTH_TEST, depth_test_);
    set(GL_CULL_FACE, cull_face_);
    set(GL_BLEND, blend_);
    set(GL_SCISSOR_TEST, scissor_);
  }

 private:
  static void set(GLenum cap, GLboolean on) { on ? glEnable(cap) : glDisable(cap); }
  GLint draw_fbo_ = 0, read_fbo_ = 0, viewport_[4] = {0, 0, 0, 0}, program_ = 0, vao_ = 0;
  GLboolean depth_test_, cull_face_, blend_, scissor_;
};

}  // namespace

void repair_depth_outliers(cv::Mat& depth_mm, double near_mm, double far_mm) {
  // Background is 0; a covered pixel outside [near, far] cannot be a visible surface.
  cv::Mat in_range, covered, bad;
  cv::inRange(depth_mm, near_mm, far_mm, in_range);
  cv::compare(depth_mm, 0.0, covered, cv::CMP_NE);
  bad = covered & ~in_range;
  if (cv::countNonZero(bad) == 0) return;
  std::vector<cv::Point> where;
  cv::findNonZero(bad, where);
  for (const cv::Point& p : where) {
    std::vector<float> good;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const cv::Point q(p.x + du, p.y + dv);
        if (q.x < 0 || q.y < 0 || q.x >= depth_mm.cols || q.y >= depth_mm.rows) continue;
        if (in_range.at<std::uint8_t>(q) != 0 && covered.at<std::uint8_t>(q) != 0) {
          good.push_back(depth_mm.at<float>(q));
        }
      }
    }
    float value = static_cast<float>(std::clamp(static_cast<double>(depth_mm.at<float>(p)), near_mm, far_mm));
    if (!good.empty()) {
      std::nth_element(good.begin(), good.begin() + good.size() / 2, good.end());
      value = good[good.size() / 2];
    }
    depth_mm.at<float>(p) = value;
  }
}

struct Renderer::Impl {
  GlContext* context = nullptr;
  std::unique_ptr<GlProgram> mesh_program;
  std::unique_ptr<GlProgram> edge_program;
  std::unique_ptr<GlProgram> coverage_program;
  // The coverage pass: a multisampled R8 target resolved into a plain one.
  int coverage_width = 0, coverage_height = 0, coverage_samples = 0;
  GLuint coverage_ms_fbo = 0, coverage_ms_rb = 0, coverage_fbo = 0, coverage_tex = 0;
  std::map<const Model*, GpuModel> models;
  GLuint empty_vao = 0;
  // Framebuffer objects, reallocated when the size changes.
  int fb_width = 0, fb_height = 0;
  GLuint geometry_fbo = 0, edge_fbo = 0;
  GLuint color_tex = 0, depth_mm_tex = 0, id_tex = 0, normal_depth_tex = 0, edge_tex = 0;
  GLuint depth_rb = 0;
  int max_size = 0;

  ~Impl() {
    context->make_current();
    for (auto& [key, gpu] : models) {
      for (auto& p : gpu.parts) free_part(p);
    }
    free_framebuffers();
    free_coverage_buffers();
    if (empty_vao != 0) glDeleteVertexArrays(1, &empty_vao);
  }

  void free_coverage_buffers() {
    glDeleteRenderbuffers(1, &coverage_ms_rb);
    glDeleteTextures(1, &coverage_tex);
    glDeleteFramebuffers(1, &coverage_ms_fbo);
    glDeleteFramebuffers(1, &coverage_fbo);
    coverage_ms_rb = coverage_tex = coverage_ms_fbo = coverage_fbo = 0;
    coverage_width = coverage_height = 0;
  }

  void ensure_coverage_buffers(int w, int h) {
    if (w == coverage_width && h == coverage_height) return;
    free_coverage_buffers();
    GLint max_samples = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    coverage_samples = std::clamp(max_samples, 1, 16);
    glGenRenderbuffers(1, &coverage_ms_rb);
    glBindRenderbuffer(GL_RENDERBUFFER, coverage_ms_rb);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, coverage_samples, GL_R8, w, h);
    glGenFramebuffers(1, &coverage_ms_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, coverage_ms_fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, coverage_ms_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw Error("renderer: multisampled coverage framebuffer " + std::to_string(w) + "x" + std::to_string(h) +
                  " (" + std::to_string(coverage_samples) + " samples) is incomplete");
    }
    coverage_tex = make_texture(GL_R8, w, h);
    glGenFramebuffers(1, &coverage_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, coverage_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, coverage_tex, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw Error("renderer: coverage framebuffer is incomplete");
    }
    gl_check("allocating the coverage framebuffers");
    coverage_width = w;
    coverage_height = h;
  }

  // Every part into the multisampled target (no depth test: coverage by any part is the union of
  // their triangles), then resolved: each pixel the mean of its samples.
  void draw_coverage(const Scene& scene, const Camera& camera) {
    ensure_coverage_buffers(camera.width, camera.height);
    glBindFramebuffer(GL_FRAMEBUFFER, coverage_ms_fbo);
    const GLenum buffer = GL_COLOR_ATTACHMENT0;
    glDrawBuffers(1, &buffer);
    glViewport(0, 0, camera.width, camera.height);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glEnable(GL_MULTISAMPLE);
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, zero);
    GlProgram& prog = *coverage_program;
    glUseProgram(prog.id());
    const Eigen::Matrix4f clip = to_float(clip_from_cam(camera));
    glUniformMatrix4fv(prog.uniform("u_clip_from_cam"), 1, GL_FALSE, clip.data());
    for_each_visible_model(scene, camera, [&](const SceneModel&, const GpuModel& gpu, const Eigen::Isometry3d& cam_from_model) {
      const Eigen::Matrix4f m = to_float(cam_from_model.matrix());
      glUniformMatrix4fv(prog.uniform("u_cam_from_model"), 1, GL_FALSE, m.data());
      for (const GpuPart& part : gpu.parts) {
        glBindVertexArray(part.vao);
        glDrawElements(GL_TRIANGLES, part.index_count, GL_UNSIGNED_INT, nullptr);
      }
    });
    glDisable(GL_MULTISAMPLE);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, coverage_ms_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, coverage_fbo);
    glBlitFramebuffer(0, 0, camera.width, camera.height, 0, 0, camera.width, camera.height, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
    gl_check("drawing the coverage pass");
  }

  void free_framebuffers() {
    GLuint textures[] = {color_tex, depth_mm_tex, id_tex, normal_depth_tex, edge_tex};
    glDeleteTextures(5, textures);
    glDeleteRenderbuffers(1, &depth_rb);
    glDeleteFramebuffers(1, &geometry_fbo);
    glDeleteFramebuffers(1, &edge_fbo);
    color_tex = depth_mm_tex = id_tex = normal_depth_tex = edge_tex = depth_rb = 0;
    geometry_fbo = edge_fbo = 0;
    fb_width = fb_height = 0;
  }

  static GLuint make_texture(GLenum internal_format, int w, int h) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, internal_format, w, h);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return tex;
  }

  void ensure_framebuffers(int w, int h) {
    if (w == fb_width && h == fb_height) return;
    free_framebuffers();
    color_tex = make_texture(GL_RGBA8, w, h);
    depth_mm_tex = make_texture(GL_R32F, w, h);
    id_tex = make_texture(GL_R16UI, w, h);
    normal_depth_tex = make_texture(GL_RGBA32F, w, h);  // normal + depth for the edge pass
    edge_tex = make_texture(GL_RGBA8, w, h);
    glGenRenderbuffers(1, &depth_rb);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);

    glGenFramebuffers(1, &geometry_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, geometry_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, depth_mm_tex, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, id_tex, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT3, GL_TEXTURE_2D, normal_depth_tex, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                              GL_COLOR_ATTACHMENT3};
    glDrawBuffers(4, buffers);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw Error("renderer: geometry framebuffer " + std::to_string(w) + "x" +
                  std::to_string(h) + " is incomplete");
    }
    glGenFramebuffers(1, &edge_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, edge_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, edge_tex, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw Error("renderer: edge framebuffer is incomplete");
    }
    gl_check("allocating framebuffers");
    fb_width = w;
    fb_height = h;
  }

  const GpuModel& gpu_model(const std::shared_ptr<const Model>& model) {
    auto it = models.find(model.get());
    if (it != models.end()) return it->second;
    GpuModel gpu;
    gpu.keep_alive = model;
    for (const auto& part : model->parts) gpu.parts.push_back(upload_part(part));
    return models.emplace(model.get(), std::move(gpu)).first->second;
  }

  // Each visible scene model with its GPU buffers and its camera-from-model transform (composed
  // in double, then cast by the caller: model-local vertices keep their precision).
  template <class Draw>
  void for_each_visible_model(const Scene& scene, const Camera& camera, Draw&& draw) {
    for (const auto& sm : scene.models) {
      if (!sm.visible) continue;
      if (!sm.model) throw Error("renderer: scene model '" + sm.name + "' has no model");
      draw(sm, gpu_model(sm.model), camera.cam_from_world * sm.world_from_model);
    }
  }

  void draw_geometry(const Scene& scene, const Camera& camera, const RenderRequest& request) {
    glBindFramebuffer(GL_FRAMEBUFFER, geometry_fbo);
    // Only the attachments the request needs are written: on a software rasteriser every
    // attachment costs memory bandwidth per pixel. Edges need ids and normals with depth.
    const bool want_color = request.color;
    const bool want_depth = request.depth;
    const bool want_ids = request.part_ids || request.mask || request.edges;
    const bool want_normals = request.edges;
    const GLenum buffers[] = {want_color ? GLenum(GL_COLOR_ATTACHMENT0) : GLenum(GL_NONE),
                              want_depth ? GLenum(GL_COLOR_ATTACHMENT1) : GLenum(GL_NONE),
                              want_ids ? GLenum(GL_COLOR_ATTACHMENT2) : GLenum(GL_NONE),
                              want_normals ? GLenum(GL_COLOR_ATTACHMENT3) : GLenum(GL_NONE)};
    glDrawBuffers(4, buffers);
    glViewport(0, 0, camera.width, camera.height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DITHER);
    glDisable(GL_MULTISAMPLE);
    const float bg[4] = {scene.background.x(), scene.background.y(), scene.background.z(), 1.0f};
    const float zero[4] = {0, 0, 0, 0};
    const GLuint zero_u[4] = {0, 0, 0, 0};
    const float far_depth = 1.0f;
    if (want_color) glClearBufferfv(GL_COLOR, 0, bg);
    if (want_depth) glClearBufferfv(GL_COLOR, 1, zero);
    if (want_ids) glClearBufferuiv(GL_COLOR, 2, zero_u);
    if (want_normals) glClearBufferfv(GL_COLOR, 3, zero);
    glClearBufferfv(GL_DEPTH, 0, &far_depth);

    GlProgram& prog = *mesh_program;
    glUseProgram(prog.id());
    const Eigen::Matrix4f clip = to_float(clip_from_cam(camera));
    glUniformMatrix4fv(prog.uniform("u_clip_from_cam"), 1, GL_FALSE, clip.data());
    if (scene.lights.size() > static_cast<std::size_t>(kMaxLights)) {
      throw Error("renderer: " + std::to_string(scene.lights.size()) + " lights, at most " +
                  std::to_string(kMaxLights) + " are supported");
    }
    // Unused light slots get colour zero: the shader loops over all kMaxLights.
    std::vector<float> dirs(3 * kMaxLights, 0.0f), colors(3 * kMaxLights, 0.0f);
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
      const Eigen::Vector3f d =
          (camera.cam_from_world.linear() * scene.lights[i].direction_in_world.normalized())
              .cast<float>();
      const Eigen::Vector3f& c = scene.lights[i].color;
      for (int k = 0; k < 3; ++k) {
        dirs[3 * i + k] = d[k];
        colors[3 * i + k] = c[k];
      }
    }
    glUniform3fv(prog.uniform("u_light_dir_cam[0]"), kMaxLights, dirs.data());
    glUniform3fv(prog.uniform("u_light_color[0]"), kMaxLights, colors.data());
    glUniform3f(prog.uniform("u_ambient"), scene.ambient.x(), scene.ambient.y(), scene.ambient.z());
    glUniform1f(prog.uniform("u_specular"), 0.25f);
    glUniform1i(prog.uniform("u_telecentric"), camera.is_pinhole() ? 0 : 1);

    GLuint next_id = 1;
    for_each_visible_model(scene, camera, [&](const SceneModel& sm, const GpuModel& gpu, const Eigen::Isometry3d& cam_from_model) {
      const Eigen::Matrix4f m = to_float(cam_from_model.matrix());
      const Eigen::Matrix3f n = cam_from_model.linear().cast<float>();
      glUniformMatrix4fv(prog.uniform("u_cam_from_model"), 1, GL_FALSE, m.data());
      glUniformMatrix3fv(prog.uniform("u_normal_cam_from_model"), 1, GL_FALSE, n.data());
      for (std::size_t i = 0; i < gpu.parts.size(); ++i, ++next_id) {
        if (next_id > 65535) throw Error("renderer: more than 65535 parts in one scene");
        const Eigen::Vector3f c = sm.color.value_or(sm.model->parts[i].color);
        glUniform3f(prog.uniform("u_base_color"), c.x(), c.y(), c.z());
        glUniform1ui(prog.uniform("u_part_id"), next_id);
        glBindVertexArray(gpu.parts[i].vao);
        glDrawElements(GL_TRIANGLES, gpu.parts[i].index_count, GL_UNSIGNED_INT, nullptr);
      }
    });
    gl_check("drawing the scene");
  }

  void draw_edges(const Camera& camera, const RenderRequest& request) {
    glBindFramebuffer(GL_FRAMEBUFFER, edge_fbo);
    glViewport(0, 0, camera.width, camera.height);
    glDisable(GL_DEPTH_TEST);
    GlProgram& prog = *edge_program;
    glUseProgram(prog.id());
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, id_tex);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, normal_depth_tex);
    glActiveTexture(GL_TEXTURE0);
    // One pixel's footprint: z / fx for a pinhole camera, 1 / sx for a telecentric one.
    Eigen::Matrix3d cam_from_pixel = Eigen::Matrix3d::Zero();
    double footprint = 0;
    if (camera.is_pinhole()) {
      cam_from_pixel = camera.pinhole().K().inverse();
      footprint = 1.0 / camera.pinhole().fx;
    } else {
      const auto& in = camera.telecentric();
      cam_from_pixel(0, 0) = 1.0 / in.sx;
      cam_from_pixel(0, 2) = -in.cx / in.sx;
      cam_from_pixel(1, 1) = 1.0 / in.sy;
      cam_from_pixel(1, 2) = -in.cy / in.sy;
      footprint = 1.0 / std::abs(in.sx);
    }
    const Eigen::Matrix3f cam_from_pixel_f = cam_from_pixel.cast<float>();
    glUniformMatrix3fv(prog.uniform("u_cam_from_pixel"), 1, GL_FALSE, cam_from_pixel_f.data());
    glUniform1f(prog.uniform("u_gap_scale"), static_cast<float>(request.silhouette_gap_px * footprint));
    glUniform1i(prog.uniform("u_telecentric"), camera.is_pinhole() ? 0 : 1);
    glUniform1f(prog.uniform("u_cos_crease"),
                static_cast<float>(std::cos(request.crease_angle_deg * M_PI / 180.0)));
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    gl_check("computing edges");
  }

  // Reads one attachment into `out`, reusing its memory when the size and type already match
  // (fresh 20 MB buffers per frame cost more in page faults than the read itself).
  void read(GLuint fbo, GLenum attachment, GLenum format, GLenum type, int cv_type,
            const Camera& camera, cv::Mat& out) {
    out.create(camera.height, camera.width, cv_type);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glReadBuffer(attachment);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, camera.width, camera.height, format, type, out.data);
    gl_check("reading back a render output");
  }

  // Staging buffers for outputs that are converted after reading.
  cv::Mat rgba_staging, ids_staging, coverage_staging;
};

Renderer::Renderer(GlContext& context) : impl_(std::make_unique<Impl>()) {
  impl_->context = &context;
  context.make_current();
  impl_->mesh_program = std::make_unique<GlProgram>("mesh.vert", "mesh.frag");
  impl_->edge_program = std::make_unique<GlProgram>("fullscreen.vert", "edges.frag");
  impl_->coverage_program = std::make_unique<GlProgram>("mesh.vert", "coverage.frag");
  glGenVertexArrays(1, &impl_->empty_vao);
  GLint tex = 0, rb = 0, vp[2] = {0, 0};
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &tex);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &rb);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, vp);
  impl_->max_size = std::min({tex, rb, vp[0], vp[1]});
  gl_check("creating the renderer");
}

Renderer::~Renderer() = default;

int Renderer::max_image_size() const { return impl_->max_size; }

RenderResult Renderer::render(const Scene& scene, const Camera& camera,
                              const RenderRequest& request) {
  RenderResult result;
  render_into(scene, camera, request, result);
  return result;
}

void Renderer::render_into(const Scene& scene, const Camera& camera, const RenderRequest& request,
                           RenderResult& result) {
  camera.validate();
  if (camera.width > impl_->max_size || camera.height > impl_->max_size) {
    throw Error("camera '" + camera.name + "': " + std::to_string(camera.width) + "x" +
                std::to_string(camera.height) + " exceeds this OpenGL's limit of " +
                std::to_string(impl_->max_size) + " px");
  }
  impl_->context->make_current();
  GlStateGuard guard;
  impl_->ensure_framebuffers(camera.width, camera.height);
  impl_->draw_geometry(scene, camera, request);
  if (request.edges) impl_->draw_edges(camera, request);
  if (request.coverage) impl_->draw_coverage(scene, camera);

  result.part_names = part_id_names(scene);
  const GLuint geo = impl_->geometry_fbo;
  if (request.color) {
    impl_->read(geo, GL_COLOR_ATTACHMENT0, GL_RGBA, GL_UNSIGNED_BYTE, CV_8UC4, camera,
                impl_->rgba_staging);
    cv::cvtColor(impl_->rgba_staging, result.color, cv::COLOR_RGBA2BGR);
  } else {
    result.color.release();
  }
  if (request.depth) {
    impl_->read(geo, GL_COLOR_ATTACHMENT1, GL_RED, GL_FLOAT, CV_32FC1, camera, result.depth_mm);
    repair_depth_outliers(result.depth_mm, camera.near_mm, camera.far_mm);
  } else {
    result.depth_mm.release();
  }
  if (request.part_ids || request.mask) {
    cv::Mat& ids = request.part_ids ? result.part_ids : impl_->ids_staging;
    impl_->read(geo, GL_COLOR_ATTACHMENT2, GL_RED_INTEGER, GL_UNSIGNED_SHORT, CV_16UC1, camera, ids);
    if (request.mask) cv::compare(ids, 0, result.mask, cv::CMP_NE);
  }
  if (!request.part_ids) result.part_ids.release();
  if (!request.mask) result.mask.release();
  if (request.coverage) {
    impl_->read(impl_->coverage_fbo, GL_COLOR_ATTACHMENT0, GL_RED, GL_UNSIGNED_BYTE, CV_8UC1, camera,
                impl_->coverage_staging);
    impl_->coverage_staging.convertTo(result.coverage, CV_32FC1, 1.0 / 255.0);
  } else {
    result.coverage.release();
  }
  if (request.edges) {
    impl_->read(impl_->edge_fbo, GL_COLOR_ATTACHMENT0, GL_RGBA, GL_UNSIGNED_BYTE, CV_8UC4, camera,
                impl_->rgba_staging);
    cv::extractChannel(impl_->rgba_staging, result.edges, 0);
  } else {
    result.edges.release();
  }
}

}  // namespace loupe
