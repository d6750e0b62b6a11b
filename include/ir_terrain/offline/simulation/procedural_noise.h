// Deterministic, band-limited value noise for textures defined in world coordinates.
//
// Every function is a pure function of its arguments and the seed (no tables, no global state),
// so rendering is reproducible byte for byte and safe from any number of threads.
// Band limiting: an octave of wavelength w is faded out as the pixel footprint f (metres of
// surface seen by one pixel) grows: full weight for w >= 4 f, none for w <= 2 f (Nyquist).
// The removed octaves contribute their mean (zero), so far texture becomes smooth, as a real
// sensor's averaging makes it, instead of aliasing.
#pragma once

#include <cstdint>

namespace ir_terrain::offline::simulation {

/// 32-bit integer hash of a lattice point and a seed (avalanching, platform independent).
std::uint32_t hashLattice(std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed);

/// Uniform value in [0, 1) from a hash.
inline double hashToUnit(std::uint32_t h) {
  return (h >> 8) * (1.0 / 16777216.0);
}

/// Value noise in [-1, 1], quintic interpolation between lattice values at integer points.
double valueNoise2(double x, double y, std::uint32_t seed);
double valueNoise3(double x, double y, double z, std::uint32_t seed);

/// Parameters of a fractal sum of value noise octaves.
struct FbmParams {
  double base_wavelength_m = 1.0;  ///< wavelength of the coarsest octave
  int octaves = 4;                 ///< each octave halves the wavelength
  double gain = 0.5;               ///< amplitude ratio between successive octaves
};

/// Fractal noise in about [-1, 1] at world point (x, y) [m], band-limited for a footprint [m].
double fbm2(double x, double y, const FbmParams& params, double footprint_m, std::uint32_t seed);
double fbm3(double x, double y, double z, const FbmParams& params, double footprint_m,
            std::uint32_t seed);

/// Weight of an octave of wavelength `wavelength_m` seen with pixel footprint `footprint_m`.
double octaveWeight(double wavelength_m, double footprint_m);

/// Hermite step: 0 below edge0, 1 above edge1.
double smoothstep(double edge0, double edge1, double x);

}  // namespace ir_terrain::offline::simulation
