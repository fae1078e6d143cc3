#include "hw/sensor_noise.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace loupe::hw {
namespace {

constexpr int kBandRows = 32;
// Below this many expected electrons the Gaussian limit of the Poisson law is too crude.
constexpr float kExactPoissonBelow = 30.0f;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Inversion of the Poisson CDF; lambda is small here, so the loop is short.
int poisson_small(double lambda, cv::RNG& rng) {
  const double u = rng.uniform(0.0, 1.0);
  double p = std::exp(-lambda), cdf = p;
  int k = 0;
  while (u > cdf && k < 200) {
    ++k;
    p *= lambda / k;
    cdf += p;
  }
  return k;
}

void require_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw Error(std::string(name) + ": must be a positive number, got " + std::to_string(v));
}

}  // namespace

void SensorOptions::check() const {
  require_positive(full_well_e, "full_well_e");
  require_positive(gain, "gain");
  if (!(read_noise_e >= 0.0) || !std::isfinite(read_noise_e))
    throw Error("read_noise_e: must be >= 0, got " + std::to_string(read_noise_e));
  if (!(black_level_dn >= 0.0 && black_level_dn < 255.0))
    throw Error("black_level_dn: must be in [0, 255), got " + std::to_string(black_level_dn));
}

cv::Mat expose_sensor(const cv::Mat& electrons, const SensorOptions& options, std::uint64_t seed,
                      std::uint64_t frame_index) {
  options.check();
  LOUPE_CHECK(electrons.type() == CV_32FC1, "expose_sensor needs a CV_32FC1 electron image");
  cv::Mat out(electrons.size(), CV_8UC1);
  const float g = static_cast<float>(options.dn_per_electron());
  const float black = static_cast<float>(options.black_level_dn) + 0.5f;  // + 0.5: round
  const float full_well = static_cast<float>(options.full_well_e);
  const float read_var = options.read_noise ? static_cast<float>(options.read_noise_e * options.read_noise_e) : 0.0f;
  const float read_sigma = std::sqrt(read_var);
  const std::uint64_t frame_key = splitmix64(splitmix64(seed) ^ (frame_index * 0xd1b54a32d192ed03ULL));
  const int bands = (electrons.rows + kBandRows - 1) / kBandRows;

  const float shot = options.shot_noise ? 1.0f : 0.0f;
  cv::parallel_for_(cv::Range(0, bands), [&, g, black, full_well, read_var, read_sigma, shot](const cv::Range& range) {
    const int cols = electrons.cols;
    cv::Mat normals(1, kBandRows * cols, CV_32FC1);
    for (int band = range.start; band < range.end; ++band) {
      cv::RNG rng(splitmix64(frame_key ^ static_cast<std::uint64_t>(band)));
      const int r0 = band * kBandRows, r1 = std::min(electrons.rows, r0 + kBandRows);
      rng.fill(normals, cv::RNG::NORMAL, 0.0, 1.0);
      // After the band's normals the same generator gives the exact Poisson draws of dark pixels.
      for (int r = r0; r < r1; ++r) {
        const float* n = normals.ptr<float>() + static_cast<std::ptrdiff_t>(r - r0) * cols;
        const float* e = electrons.ptr<float>(r);
        std::uint8_t* o = out.ptr<std::uint8_t>(r);
        // Gaussian shot and read noise, one draw of their summed variance (vectorised) ...
        for (int c = 0; c < cols; ++c) {
          const float mean = std::max(e[c], 0.0f);
          const float s = std::clamp(mean + std::sqrt(shot * mean + read_var) * n[c], 0.0f, full_well);
          o[c] = static_cast<std::uint8_t>(static_cast<int>(std::min(s * g + black, 255.5f)));
        }
        // ... and exact Poisson shot noise where too few electrons are expected for that.
        if (!options.shot_noise) continue;
        for (int c = 0; c < cols; ++c) {
          const float mean = std::max(e[c], 0.0f);
          if (mean >= kExactPoissonBelow) continue;
          const float s = std::clamp(static_cast<float>(poisson_small(mean, rng)) + read_sigma * n[c], 0.0f, full_well);
          o[c] = static_cast<std::uint8_t>(static_cast<int>(std::min(s * g + black, 255.5f)));
        }
      }
    }
  });
  return out;
}

}  // namespace loupe::hw
