#pragma once
// The sensor of a simulated camera: expected photo-electrons per pixel -> an 8-bit frame with
// photon shot noise, read noise, analog gain, black level, quantisation and clipping.
// Reproducible: the same (seed, frame_index) gives the same frame bit for bit, on any number of
// threads, because every band of rows draws from its own generator seeded from (seed, frame, band).
#include <cstdint>
#include <opencv2/core.hpp>

namespace loupe::hw {

struct SensorOptions {
  // Defaults: a Sony ICX625 class CCD (2448 x 2050, 3.45 um), as in both papers' cameras.
  double full_well_e = 15000.0;  // electrons at saturation
  double read_noise_e = 10.0;    // Gaussian, rms electrons
  double gain = 1.0;             // analog gain; at 1 the full well maps to 255 DN
  double black_level_dn = 0.0;   // offset added before quantisation
  bool shot_noise = true;        // Poisson photon noise
  bool read_noise = true;

  // DN per electron.
  double dn_per_electron() const { return gain * 255.0 / full_well_e; }
  // Throws loupe::Error naming the field ("full_well_e: ...").
  void check() const;
};

// `electrons`: CV_32FC1, the expected photo-electrons of every pixel (>= 0; values beyond the
// full well saturate). Returns CV_8UC1: clip(round(gain_dn * (e + noise) + black_level)).
// Shot noise is exact Poisson below 30 expected electrons and its Gaussian limit above (the
// variance is the same; the skew left out is below 0.2 % of the mean there).
cv::Mat expose_sensor(const cv::Mat& electrons, const SensorOptions& options, std::uint64_t seed,
                      std::uint64_t frame_index);

}  // namespace loupe::hw
