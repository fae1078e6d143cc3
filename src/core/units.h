#pragma once
// Inside loupe lengths are millimetres and angles radians; these convert at the edges.
#include <numbers>

namespace loupe {

constexpr double kPi = std::numbers::pi;

constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }
constexpr double um_to_mm(double um) { return um * 1e-3; }
constexpr double mm_to_um(double mm) { return mm * 1e3; }

namespace literals {
constexpr double operator""_deg(long double v) { return deg_to_rad(static_cast<double>(v)); }
constexpr double operator""_deg(unsigned long long v) { return deg_to_rad(static_cast<double>(v)); }
constexpr double operator""_um(long double v) { return um_to_mm(static_cast<double>(v)); }
constexpr double operator""_um(unsigned long long v) { return um_to_mm(static_cast<double>(v)); }
constexpr double operator""_mm(long double v) { return static_cast<double>(v); }
constexpr double operator""_mm(unsigned long long v) { return static_cast<double>(v); }
}  // namespace literals

}  // namespace loupe
