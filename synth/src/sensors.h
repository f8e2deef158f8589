// Sensor realism for the synthetic generator (private).
#pragma once

#include <bisector/synth/generator.h>

#include <vector>

namespace bisector::synth {

/// The samples 16 sensors report for `truth` (one device frame per truth frame, sensors in
/// id order within a frame), with noise, dropouts and distortion per `re`.
std::vector<SensorSample> sense(const std::vector<FrameTruth>& truth, const RigConfig& rig,
                                const SensorRealism& re, uint64_t seed, double rate);

}  // namespace bisector::synth
