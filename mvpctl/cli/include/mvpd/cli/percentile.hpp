// Percentiles of measured samples (latency, skew) for the tools' reports. One unit convention in
// every mvpd program: the quantile is a fraction, q in [0, 1] (0.5 = median, 0.99 = p99, 1 =
// max), as in mvpd::service::LatencyHistogram, which works on histogram buckets instead.
// Pure function; thread-safe.
#pragma once

#include <vector>

namespace mvpd::cli {

// Linear interpolation between the closest ranks (numpy's default): sorted sample q * (n - 1).
// The samples keep their unit. 0 for no samples; q outside [0, 1] is clamped.
double percentile(std::vector<double> samples, double q);

}  // namespace mvpd::cli
