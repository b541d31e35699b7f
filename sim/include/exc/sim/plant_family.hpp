// A seeded family of plausible excavator plants (nothing may be tuned to one machine), and the published
// ranges a plant's figures are judged against (exc-bench plant_realism, the sim tests).
//
// make_family_plant(seed) scales the ze205e plant (25 t) to an operating mass drawn from 5-40 t:
// lengths with s = (m / 25 t)^(1/3), link masses with s^3, inertias with s^5, cylinder areas with
// s^2.5 (the pressure a smaller machine runs at is lower, so its bores shrink slower than s^1.5),
// valve and pump flows so that stroke times stay those of the class, pump power with s^3; then
// perturbs every group by a few per cent, and draws the valve (dead zone 15-32 % per direction,
// spool lag 50-150 ms, dead time 20-60 ms, hysteresis 2-9 %; the more worn, the higher the floor
// of these three draws), the wear (leakage from new to worn) and the sensors (mounting offsets up
// to +-12 deg, either axis, either sign, the cab sensor too). From a stream of its own the seed
// also draws the inclinometer model (a quarter accelerometer-only with no dynamic compensation,
// the rest fused) and the soil (loam, stiff clay or sand/gravel, one third each, docs/SOIL.md,
// with the bucket sized to the machine and to the material's loose density).
// Every plant it returns has passed the plant file's validation (compute_stroke_limits and the
// range checks of plant_config.cpp); a draw that does not is drawn again from the next sub-seed.
//
// Deterministic: the same seed gives the same plant on every platform (exc::sim::Rng).
// Allocates; not for the 100 Hz loop.
#pragma once

#include <cstdint>
#include <string>

#include "exc/sim/plant_config.hpp"

namespace exc::sim {

/// A plant of the family. name = "family-SEED", source_file = "family:SEED".
[[nodiscard]] PlantConfig make_family_plant(std::uint64_t seed);

/// Share of the family's members whose inclinometers are accelerometer-only.
inline constexpr double kFamilyAccelerometerShare = 0.25;

/// Sets the soil parameters of `s` to the family's figures for `material` (docs/SOIL.md gives
/// them with their sources; kOther gives loam); leaves geometry and bucket alone.
void family_soil(SoilMaterial material, SoilConfig& s);

/// Operating mass of the machine make_family_plant(seed) describes [kg] (5000 .. 40000).
[[nodiscard]] double family_operating_mass_kg(std::uint64_t seed);

/// The spool's effective dead zone as a duty fraction, as seen from the command: the pilot
/// opens it only once the duty has crossed the dead zone plus half the hysteresis band.
[[nodiscard]] inline double effective_deadzone(const ValveConfig& v, bool positive) noexcept {
  return (positive ? v.deadzone_pos : v.deadzone_neg) + 0.5 * v.hysteresis;
}

/// A closed range [lo, hi] with its source, for "within / outside" verdicts.
struct PublishedRange {
  double lo = 0.0;
  double hi = 0.0;
  const char* source = "";
  [[nodiscard]] bool contains(double v) const noexcept { return v >= lo && v <= hi; }
};

/// Published figures of 20 t class machines (maker data sheets named in each entry) and the
/// literature ranges of docs/PLANT.md.
namespace published {
// Full-stroke times [s], no load (CAT 323F and Hyundai R300LC-9S, widened to the 20 t class
// spans quoted with them). Index: joint; [0] = theta up (boom up, stick out, bucket curl).
inline constexpr PublishedRange kBoomUp{2.8, 4.5, "CAT 323F 3.1 s, Hyundai R300LC-9S 4.0 s, class 3-4.5 s"};
inline constexpr PublishedRange kBoomDown{1.6, 3.0, "CAT 323F 1.8 s, Hyundai R300LC-9S 2.5 s"};
inline constexpr PublishedRange kStickOut{2.3, 4.0, "CAT 323F 2.5 s, Hyundai 3.2 s, class 2.5-4 s"};
inline constexpr PublishedRange kStickIn{2.5, 4.0, "CAT 323F 3.2 s, Hyundai 3.3 s, class 2.5-4 s"};
inline constexpr PublishedRange kBucketCurl{2.2, 4.0, "CAT 323F 3.8 s, Hyundai 2.4 s"};
inline constexpr PublishedRange kBucketDump{1.5, 2.6, "CAT 323F 2.0 s, Hyundai 2.4 s"};
/// Boom up time / boom down time (CAT 323F 1.72, Hyundai 1.60).
inline constexpr PublishedRange kBoomUpDownRatio{1.35, 1.9, "CAT 323F 1.72, Hyundai R300LC-9S 1.60"};
/// Peak joint speeds at full duty [rad/s] (maker figures, docs/PLANT.md).
inline constexpr PublishedRange kBoomUpSpeed{0.25, 0.6, "about 0.4 rad/s up"};
inline constexpr PublishedRange kBoomDownSpeed{0.4, 1.0, "about 0.7 rad/s down"};
inline constexpr PublishedRange kStickSpeed{0.45, 1.1, "0.6-0.85 rad/s"};
inline constexpr PublishedRange kBucketPeakSpeed{0.6, 2.2, "about 0.8 average, up to about 2 near full curl"};
/// Spool dead zone, duty fraction; the family is drawn from 15-32 %.
inline constexpr PublishedRange kDeadzone{0.15, 0.30, "pilot spring preload: spools open at 15-30 %"};
inline constexpr PublishedRange kFamilyDeadzone{0.15, 0.32, "the family: 15-32 % per direction"};
/// The family's valve timing ranges, new to worn.
inline constexpr PublishedRange kFamilyHysteresis{0.02, 0.09, "the family: 2 % (new) to 9 % (worn)"};
inline constexpr PublishedRange kFamilyDeadTime{0.020, 0.060, "the family: 20 to 60 ms"};
inline constexpr PublishedRange kFamilySpoolLag{0.050, 0.150, "the family: 50 to 150 ms"};
inline constexpr PublishedRange kHysteresis{0.03, 0.05, "proportional pilot valves 3-5 %"};
inline constexpr PublishedRange kDeadTime{0.020, 0.040, "main spool dead time 20-40 ms"};
inline constexpr PublishedRange kSpoolLag{0.060, 0.120, "main spool first-order lag 60-120 ms"};
/// After a full-speed boom stop: time until the boom stays within 0.2 deg of where it ends [s],
/// and the first bounce (half peak-to-peak) [deg]: "a short bounce" (docs/PLANT.md).
inline constexpr PublishedRange kSettleTime{0.0, 1.5, "a short bounce: settled within 0.2 deg in <= 1.5 s"};
inline constexpr PublishedRange kResidualAmplitude{0.0, 0.6, "first bounce <= 0.6 deg (docs/PLANT.md)"};
/// Boom drift at zero duty, loaded arm [deg/min] (docs/PLANT.md: shop-manual cylinder drift limits).
inline constexpr PublishedRange kDrift{0.0, 0.5, "cylinder drift of a few mm per minute at most"};
/// Full-speed mid-stroke stops (exc-bench plant_realism; argued in docs/PLANT.md "Stops").
/// Coast: the spool closes over its dead time and about two lags (0.15-0.25 s) while the joint
/// decelerates against its port relief, so a joint at 0.4-0.8 rad/s travels a few degrees.
inline constexpr PublishedRange kStopCoast{0.0, 5.0,
                                           "a few deg: speed x valve closing time / 2 + relief stop"};
/// Fall-back after the coast: the holding chamber is compressed from tank to holding pressure
/// (V dp / beta); with make-up checks it starts at tank, not at a vacuum.
/// Negative: the joint crept on after its first turn instead (no fall-back).
inline constexpr PublishedRange kStopFallBack{-0.5, 1.0, "holding chamber recompressed from tank: <= 1 deg"};
/// Damping ratio of a cylinder-load mode with cross-port relief, leakage and seal friction.
inline constexpr PublishedRange kStopDamping{0.1, 0.3, "valve-controlled cylinder with load: 0.1-0.3"};
/// Lowest chamber pressure over strokes and stops [MPa]: make-up checks hold every chamber near
/// tank (0.2 MPa minus 0.02-0.05 cracking minus the drop at the make-up flow).
inline constexpr PublishedRange kMinChamberPressure{0.05, 1.0, "make-up checks: tank - cracking - flow drop"};
}  // namespace published

}  // namespace exc::sim
