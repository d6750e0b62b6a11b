#include "ir_terrain/offline/simulation/procedural_noise.h"

#include <algorithm>
#include <cmath>

namespace ir_terrain::offline::simulation {

std::uint32_t hashLattice(std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed) {
  std::uint32_t h = seed * 0x9E3779B9u;
  h ^= static_cast<std::uint32_t>(x) * 0x8DA6B343u;
  h ^= static_cast<std::uint32_t>(y) * 0xD8163841u;
  h ^= static_cast<std::uint32_t>(z) * 0xCB1AB31Fu;
  h = (h ^ (h >> 16)) * 0x7FEB352Du;
  h = (h ^ (h >> 15)) * 0x846CA68Bu;
  return h ^ (h >> 16);
}

namespace {

inline double quintic(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}
inline double lattice(std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed) {
  return hashToUnit(hashLattice(x, y, z, seed)) * 2.0 - 1.0;
}
inline double lerp(double a, double b, double t) {
  return a + (b - a) * t;
}

}  // namespace

double valueNoise2(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  const double tx = quintic(x - fx), ty = quintic(y - fy);
  const double a = lerp(lattice(ix, iy, 0, seed), lattice(ix + 1, iy, 0, seed), tx);
  const double b = lerp(lattice(ix, iy + 1, 0, seed), lattice(ix + 1, iy + 1, 0, seed), tx);
  return lerp(a, b, ty);
}

double valueNoise3(double x, double y, double z, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy),
             iz = static_cast<std::int32_t>(fz);
  const double tx = quintic(x - fx), ty = quintic(y - fy), tz = quintic(z - fz);
  double plane[2];
  for (int k = 0; k < 2; ++k) {
    const double a = lerp(lattice(ix, iy, iz + k, seed), lattice(ix + 1, iy, iz + k, seed), tx);
    const double b =
        lerp(lattice(ix, iy + 1, iz + k, seed), lattice(ix + 1, iy + 1, iz + k, seed), tx);
    plane[k] = lerp(a, b, ty);
  }
  return lerp(plane[0], plane[1], tz);
}

double octaveWeight(double wavelength_m, double footprint_m) {
  return std::clamp((wavelength_m / std::max(footprint_m, 1e-9) - 2.0) * 0.5, 0.0, 1.0);
}

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

namespace {

// Sum of octaves normalised by the total amplitude of all octaves (filtered or not), so that
// filtering lowers the variance instead of rescaling what is left.
template <typename NoiseAt>
double fractalSum(const FbmParams& p, double footprint_m, std::uint32_t seed, NoiseAt noise) {
  double sum = 0, norm = 0, amplitude = 1, wavelength = p.base_wavelength_m;
  for (int i = 0; i < p.octaves; ++i) {
    const double w = octaveWeight(wavelength, footprint_m);
    if (w > 0) sum += amplitude * w * noise(1.0 / wavelength, seed + 1013u * i);
    norm += amplitude;
    amplitude *= p.gain;
    wavelength *= 0.5;
  }
  return norm > 0 ? sum / norm * 1.6 : 0.0;  // 1.6 brings a typical sum near [-1, 1]
}

}  // namespace

double fbm2(double x, double y, const FbmParams& p, double footprint_m, std::uint32_t seed) {
  return fractalSum(p, footprint_m, seed,
                    [&](double f, std::uint32_t s) { return valueNoise2(x * f, y * f, s); });
}

double fbm3(double x, double y, double z, const FbmParams& p, double footprint_m,
            std::uint32_t seed) {
  return fractalSum(p, footprint_m, seed,
                    [&](double f, std::uint32_t s) { return valueNoise3(x * f, y * f, z * f, s); });
}

}  // namespace ir_terrain::offline::simulation
