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

  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    cv::Mat normals(1, kBandRows * electrons.cols, CV_32FC1);
    for (int band = range.start; band < range.end; ++band) {
      cv::RNG rng(splitmix64(frame_key ^ static_cast<std::uint64_t>(band)));
      const int r0 = band * kBandRows, r1 = std::min(electrons.rows, r0 + kBandRows);
      rng.fill(normals, cv::RNG::NORMAL, 0.0, 1.0);
      const float* n = normals.ptr<float>();
      for (int r = r0; r < r1; ++r) {
        const float* e = electrons.ptr<float>(r);
        std::uint8_t* o = out.ptr<std::uint8_t>(r);
        for (int c = 0; c < electrons.cols; ++c, ++n) {
          const float mean = std::max(e[c], 0.0f);
          float s;
          if (!options.shot_noise) {
            s = mean + read_sigma * *n;
          } else if (mean >= kExactPoissonBelow) {
            // Shot and read noise are then both Gaussian: one draw of their summed variance.
            s = mean + std::sqrt(mean + read_var) * *n;
          } else {
            s = static_cast<float>(poisson_small(mean, rng)) + read_sigma * *n;
          }
          s = std::clamp(s, 0.0f, full_well);
          o[c] = cv::saturate_cast<std::uint8_t>(static_cast<int>(std::min(s * g + black, 255.5f)));
        }
      }
    }
  });
  return out;
}

}  // namespace loupe::hw
