// Which settings of a rig can change while mvpd runs (SIGHUP reload) and which need a restart.
// Every field of every schema struct is classified beside the schema (the field tables of
// config/src/schema.cpp; the rig, camera and source fields in compare.cpp), so that a new field
// cannot be forgotten: tests/config/compare_test.cpp counts each struct's fields at compile time
// and fails when the comparison classifies a different number.
//
// Pure functions of their arguments; thread-safe; never block or fail.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "mvpd/config/rig.hpp"

namespace mvpd::config {

enum class Reload {
  kHot,      // applied by the running daemon (log level, score threshold, health periods)
  kRestart,  // baked into open devices, loaded weights or DDS entities
  kIgnored,  // not a setting of the running service (where the file lives, input units)
};

struct FieldChange {
  std::string field;  // e.g. "cameras[1].source.fps", "inference.score_threshold"
  Reload reload = Reload::kRestart;
  // What a restart would re-create, as the daemon says it: "cameras/calibration", "sync",
  // "inference model/device", "tracking (the tracker is built at start)",
  // "transport (DDS QoS is fixed when a writer is created)",
  // "rig name"; empty for hot and ignored fields.
  std::string group;
};

struct RigDiff {
  std::vector<FieldChange> changes;  // in schema order

  bool restart_needed() const;
  // True when `field` (as in FieldChange::field) changed.
  bool changed(const std::string& field) const;
  // "changes to cameras/calibration, sync need a restart" (each group once, in schema order), or
  // "" when nothing needs a restart: the daemon's reload log line.
  std::string restart_sentence() const;
};

// Every field that differs between `old` and `now`, classified.
RigDiff compare(const RigConfig& old, const RigConfig& now);
inline bool restart_needed(const RigConfig& old, const RigConfig& now) {
  return compare(old, now).restart_needed();
}

// Copies every hot field (Reload::kHot) of `now` into `running`: what the daemon does on reload
// once it has applied those fields, so that the next reload compares against what runs.
void take_hot(RigConfig& running, const RigConfig& now);

// For the completeness test: per schema struct ("RigConfig", "SourceOptions", "GigeOptions", ...)
// the number of its fields compare() classifies. Computed by running the comparison itself over
// a rig with one camera of each source type, so it cannot drift from what compare() does.
std::map<std::string, int> classified_field_counts();

}  // namespace mvpd::config
