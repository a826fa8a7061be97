// MvP forward pass in functional ATen. Each step names the official code it mirrors; the
// operation order follows the authors' float32 code where rounding could differ.
#include "mvpd/inference/core/network.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <c10/util/SmallVector.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace mvpd::inference {
namespace {

// The parts of a weight name joined in one per-thread buffer, which keeps its capacity: the
// names of a frame set's lookups ("backbone.layer3.1" + ".conv2.weight") cost no allocation.
// The reference is valid until the calling thread's next joined(); use it at once.
const std::string& joined(std::string_view a, std::string_view b, std::string_view c = {}) {
  thread_local std::string buffer;
  buffer.assign(a.data(), a.size());
  buffer.append(b.data(), b.size());
  buffer.append(c.data(), c.size());
  return buffer;
}

// A name prefix such as "decoder.layers.3" in a buffer on the stack (no heap allocation).
class NamePrefix {
 public:
  NamePrefix& add(std::string_view text) {
    const std::size_t n = std::min(text.size(), sizeof buf_ - 1 - size_);
    std::memcpy(buf_ + size_, text.data(), n);
    size_ += n;
    return *this;
  }
  NamePrefix& add(int value) {
    char digits[16];
    const int n = std::snprintf(digits, sizeof digits, "%d", value);
    return add(std::string_view(digits, n > 0 ? static_cast<std::size_t>(n) : 0));
  }
  operator std::string_view() const { return std::string_view(buf_, size_); }

 private:
  char buf_[128];
  std::size_t size_ = 0;
};

template <typename Map>
auto find_part(const Map& map, std::string_view a, std::string_view b, std::string_view c = {}) {
  return map.find(joined(a, b, c));
}

template <typename Map>
const auto& at_part(const Map& map, std::string_view a, std::string_view b,
                    std::string_view c = {}) {
  auto it = find_part(map, a, b, c);
  TORCH_CHECK(it != map.end(), "internal: weight ", joined(a, b, c), " not loaded");
  return it->second;
}

// The bilinear corners of a sampling point at pixel coordinates (x, y) of a w x h level, weighed
// as grid_sample weighs them (zeros outside, align_corners=False) and scaled by a: f(cy * w + cx,
// weight) for each corner inside the level.
template <typename F>
inline void for_each_corner(float x, float y, int64_t w, int64_t h, float a, const F& f) {
  // Outside (-1, w) x (-1, h) every corner is outside or has weight 0 (NaN too).
  if (!(x > -1.0f && x < static_cast<float>(w) && y > -1.0f && y < static_cast<float>(h))) return;
  const float x0f = std::floor(x), y0f = std::floor(y);
  const int64_t x0 = static_cast<int64_t>(x0f), y0 = static_cast<int64_t>(y0f);
  const float fx = x - x0f, fy = y - y0f;
  for (int dy = 0; dy < 2; ++dy) {
    const int64_t cy = y0 + dy;
    if (cy < 0 || cy >= h) continue;
    for (int dx = 0; dx < 2; ++dx) {
      const int64_t cx = x0 + dx;
      if (cx < 0 || cx >= w) continue;
      f(cy * w + cx, (dx ? fx : 1.0f - fx) * (dy ? fy : 1.0f - fy) * a);
    }
  }
}

// The attention-weighted bilinear gathers of ProjAttn's fast path on the CPU, fused: for every
// bag b (a (view, query, head), or a (view, query) for the reference features), over levels l
// and points p with normalised location loc and attention weight a:
//   out[b] = sum a * w_corner * rows_l[corner],  mass[b] = sum a * w_corner,
// with grid_sample's bilinear corners (zeros outside, align_corners=False: pixel x = loc * w -
// 0.5). One pass replaces ~25 elementwise ATen operations per level plus embedding_bag, each of
// which walked the whole [V, Q, H, P] index tensors (the decoder was dominated by them).
// rows[l]: level l's pixel-major rows [V * h * w, cin], contiguous float32. loc: [bags, L, P, 2]
// contiguous; attn: [bags, L, P] or nullptr (all 1). out: [bags, cin]; mass: [bags] or nullptr.
void gather_bags_cpu(c10::ArrayRef<at::Tensor> rows, c10::ArrayRef<int64_t> level_h,
                     c10::ArrayRef<int64_t> level_w, const float* loc, const float* attn,
                     int64_t bags, int64_t bags_per_view, int64_t P, float* out, float* mass) {
  const int64_t L = static_cast<int64_t>(rows.size());
  const int64_t cin = rows[0].size(1);
  c10::SmallVector<const float*, 8> base(rows.size());
  for (int64_t l = 0; l < L; ++l) base[l] = rows[l].data_ptr<float>();
  at::parallel_for(0, bags, 16, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const int64_t v = b / bags_per_view;
      float* o = out + b * cin;
      std::fill(o, o + cin, 0.0f);
      float m = 0;
      for (int64_t l = 0; l < L; ++l) {
        const int64_t h = level_h[l], w = level_w[l];
        const float* view_rows = base[l] + v * h * w * cin;
        for (int64_t p = 0; p < P; ++p) {
          const int64_t k = (b * L + l) * P + p;
          const float a = attn != nullptr ? attn[k] : 1.0f;
          const float x = loc[2 * k] * static_cast<float>(w) - 0.5f;
          const float y = loc[2 * k + 1] * static_cast<float>(h) - 0.5f;
          for_each_corner(x, y, w, h, a, [&](int64_t pixel, float wgt) {
            m += wgt;
            const float* r = view_rows + pixel * cin;
            for (int64_t c = 0; c < cin; ++c) o[c] += wgt * r[c];
          });
        }
      }
      if (mass != nullptr) mass[b] = m;
    }
  });
}

// ProjAttn's input on the CPU fast path in one pass: x[v, q, l] = query[q] + the bilinear sample
// of level l at the layer's reference point, grid_sample's arithmetic at the clamped location
// clamp(2 ref - 1, -1.1, 1.1) (zeros outside, align_corners=False), as the ATen path computes it
// with ~15 small operations and a stack per layer. rows[l]: [V * h * w, C]; ref: [V * Lq, F, 2];
// query: [Lq, C]; x: [V * Lq, F, C].
void reference_features_cpu(c10::ArrayRef<const float*> rows, c10::ArrayRef<int64_t> level_h,
                            c10::ArrayRef<int64_t> level_w, const float* ref, const float* query,
                            int64_t V, int64_t Lq, int64_t C, float* x) {
  const int64_t F = static_cast<int64_t>(rows.size());
  at::parallel_for(0, V * Lq * F, 64, [&](int64_t i0, int64_t i1) {
    for (int64_t i = i0; i < i1; ++i) {
      const int64_t vq = i / F, l = i % F, v = vq / Lq, q = vq % Lq;
      const int64_t h = level_h[l], w = level_w[l];
      const float gx = std::min(std::max(ref[2 * i] * 2.0f - 1.0f, -1.1f), 1.1f);
      const float gy = std::min(std::max(ref[2 * i + 1] * 2.0f - 1.0f, -1.1f), 1.1f);
      const float px = (gx + 1.0f) * 0.5f * static_cast<float>(w) - 0.5f;
      const float py = (gy + 1.0f) * 0.5f * static_cast<float>(h) - 0.5f;
      float* o = x + i * C;
      std::fill(o, o + C, 0.0f);
      const float* view_rows = rows[l] + v * h * w * C;
      for_each_corner(px, py, w, h, 1.0f, [&](int64_t pixel, float wgt) {
        const float* r = view_rows + pixel * C;
        for (int64_t c = 0; c < C; ++c) o[c] += wgt * r[c];
      });
      const float* qr = query + q * C;
      for (int64_t c = 0; c < C; ++c) o[c] += qr[c];
    }
  });
}

// GCC and clang build these loops for AVX-512, AVX2+FMA and baseline x86-64 and pick one at
// load time (ifunc): the project is built for the baseline, where they would be 4 floats wide.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__clang__)
#define MVPD_SIMD_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define MVPD_SIMD_CLONES
#endif

// e^x in float32 within ~1 ulp (Cephes' expf: x = n ln2 + r, |r| <= ln2 / 2, a degree-6
// polynomial in r, times 2^n), written so the compiler vectorises it: the softmaxes of the
// CPU loops take thousands of exponentials per query, and std::exp is a scalar call.
// Arguments below -87.3 give e^-87.3 (the smallest normal float) instead of a subnormal.
inline float vector_exp(float x) {
  x = std::min(std::max(x, -87.3f), 88.7f);
  // Round x / ln2 to the nearest integer with the 1.5 * 2^23 trick (no libm call).
  const float n = (x * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  const float r = (x - n * 0.693359375f) + n * 2.12194440e-4f;
  const float z = r * r;
  const float p = ((((((1.9875691500e-4f * r + 1.3981999507e-3f) * r + 8.3334519073e-3f) * r +
                      4.1665795894e-2f) *
                         r +
                     1.6666665459e-1f) *
                        r +
                    5.0000001201e-1f) *
                   z) +
                  r + 1.0f;
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// ProjAttn's fast path on the CPU in one pass per bag b = (view, query, head), for one layer:
// the softmax of the bag's F * P attention logits, the sampling locations (reference + offset /
// level size), the attention-weighted bilinear sum s of [feature, ray] rows and its weight mass
// m (as gather_bags_cpu), then the head's slice of rayconv on the sum:
//   out[b] = W_h s + b_h m.
// It replaces the materialised [bags, cin] sums, the einsum over heads and the ~15 elementwise
// ATen operations on [V, Q, H, F, P, 2] of every layer.
struct ProjAttnCpu {
  c10::SmallVector<const float*, 8> feats;  // per level: pixel-major [V * h * w, cf]
  c10::SmallVector<const float*, 8> rays;   // per level: pixel-major [V * h * w, cr] (cr may be 0)
  c10::SmallVector<int64_t, 8> h, w;
  const float* reference;  // [V * Lq, F, 2]
  const float* offsets;    // [V * Lq, H, F, P, 2] (the official views of the linear's output)
  const float* logits;     // [V * Lq, H, F * P]
  const float* wt;         // rayconv weight per head, transposed: [H, cin, D]
  const float* bias;       // [H * D]
  int64_t Lq, H, F, P, D, cf, cr;  // rayconv's input is [feature (cf), ray (cr)]
  float* out;                      // [V * Lq, H * D]
};

// The softmax of a bag's n attention logits into a (float32; max subtracted, as ATen's).
// Inline, so each SIMD build of its callers gets its own.
inline void bag_softmax(const float* logits, int64_t n, float* a) {
  float mx = logits[0];
  for (int64_t i = 1; i < n; ++i) mx = std::max(mx, logits[i]);
  float sum = 0;
  for (int64_t i = 0; i < n; ++i) a[i] = vector_exp(logits[i] - mx);
  for (int64_t i = 0; i < n; ++i) sum += a[i];
  for (int64_t i = 0; i < n; ++i) a[i] /= sum;
}

struct Corner {
  const float* feature;
  const float* ray;
  float weight;
};

MVPD_SIMD_CLONES
// Phase 1 of a bag: the softmax of its logits into a, its in-image corners (row, weight) into
// corners, each row prefetched; returns the number of corners, the weight mass in *mass.
int64_t projattn_corners(const ProjAttnCpu& k, int64_t b, float* a, Corner* corners, float* mass) {
  const int64_t FP = k.F * k.P;
  const int64_t vq = b / k.H, v = vq / k.Lq;
  bag_softmax(k.logits + b * FP, FP, a);

  const int64_t cf = k.cf, cr = k.cr;
  int64_t n = 0;
  float m = 0;
  for (int64_t l = 0; l < k.F; ++l) {
    const int64_t h = k.h[l], w = k.w[l];
    const float fw = static_cast<float>(w), fh = static_cast<float>(h);
    const int64_t view_base = v * h * w;
    const float* ref = k.reference + (vq * k.F + l) * 2;
    for (int64_t p = 0; p < k.P; ++p) {
      const float* off = k.offsets + ((b * k.F + l) * k.P + p) * 2;
      const float wgt_a = a[l * k.P + p];
      const float x = (ref[0] + off[0] / fw) * fw - 0.5f;
      const float y = (ref[1] + off[1] / fh) * fh - 0.5f;
      for_each_corner(x, y, w, h, wgt_a, [&](int64_t level_pixel, float wgt) {
        m += wgt;
        const int64_t pixel = view_base + level_pixel;
        const float* r = k.feats[l] + pixel * cf;
        for (int64_t byte = 0; byte < cf * 4; byte += 64)
          __builtin_prefetch(reinterpret_cast<const char*>(r) + byte);
        corners[n++] = {r, cr > 0 ? k.rays[l] + pixel * cr : nullptr, wgt};
      });
    }
  }
  *mass = m;
  return n;
}

// Phase 2: the weighted sum of the corners' [feature, ray] rows, then the head's rayconv slice.
MVPD_SIMD_CLONES
void projattn_sum(const ProjAttnCpu& k, int64_t b, const Corner* corners, int64_t n, float m,
                  float* s, float* acc) {
  const int64_t vq = b / k.H, head = b % k.H;
  const int64_t cf = k.cf, cr = k.cr, cin = cf + cr;
  std::fill(s, s + cin, 0.0f);
  for (int64_t i = 0; i < n; ++i) {
    const float wgt = corners[i].weight;
    const float* r = corners[i].feature;
    for (int64_t c = 0; c < cf; ++c) s[c] += wgt * r[c];
    if (cr > 0)
      for (int64_t c = 0; c < cr; ++c) s[cf + c] += wgt * corners[i].ray[c];
  }

  // The head's rayconv slice with four independent accumulators over the cin inputs (acc holds
  // 4 * D floats): one would make every input wait for the last.
  const int64_t D = k.D;
  const float* wt = k.wt + head * cin * D;
  std::fill(acc, acc + 4 * D, 0.0f);
  int64_t c = 0;
  for (; c + 4 <= cin; c += 4)
    for (int64_t u = 0; u < 4; ++u) {
      const float sc = s[c + u];
      const float* wc = wt + (c + u) * D;
      float* au = acc + u * D;
      for (int64_t d = 0; d < D; ++d) au[d] += wc[d] * sc;
    }
  for (; c < cin; ++c) {
    const float sc = s[c];
    const float* wc = wt + c * D;
    for (int64_t d = 0; d < D; ++d) acc[d] += wc[d] * sc;
  }
  float* o = k.out + vq * k.H * D + head * D;
  const float* bh = k.bias + head * D;
  for (int64_t d = 0; d < D; ++d)
    o[d] = ((acc[d] + acc[D + d]) + (acc[2 * D + d] + acc[3 * D + d])) + bh[d] * m;
}

// The bags of a chunk in a pipeline: the next bag's corners are found and prefetched before the
// current bag's rows are summed, so its rows arrive while the current ones are added (waiting on
// each scattered row in turn left the loop stalled on memory).
void projattn_cpu(const ProjAttnCpu& k, int64_t bags) {
  at::parallel_for(0, bags, 16, [&](int64_t b0, int64_t b1) {
    // On the stack for d_model up to 1021 and F * P up to 64 (larger spill to the heap).
    c10::SmallVector<float, 1024> s(static_cast<std::size_t>(k.cf + k.cr));
    c10::SmallVector<float, 64> a(static_cast<std::size_t>(k.F * k.P));
    c10::SmallVector<float, 256> acc(static_cast<std::size_t>(4 * k.D));
    const int64_t most = 4 * k.F * k.P;
    c10::SmallVector<Corner, 512> corners(static_cast<std::size_t>(2 * most));
    float mass[2];
    int64_t count[2];
    count[0] = projattn_corners(k, b0, a.data(), corners.data(), &mass[0]);
    for (int64_t b = b0; b < b1; ++b) {
      const int cur = static_cast<int>((b - b0) & 1), next = 1 - cur;
      if (b + 1 < b1)
        count[next] =
            projattn_corners(k, b + 1, a.data(), corners.data() + next * most, &mass[next]);
      projattn_sum(k, b, corners.data() + cur * most, count[cur], mass[cur], s.data(), acc.data());
    }
  });
}

// ProjAttn's fast path on the CPU with rayconv's feature part applied before the sampling, as
// the authors and Deformable DETR order it: sum a * w * (W_f x) over the corners. Bilinear
// sampling is linear, so this equals projattn_cpu's W (sum a * w * [x, r]) + b m up to rounding,
// but each corner reads the head's D projected channels (one or two cache lines) instead of
// the whole cf-float feature row (8-16 lines): those scattered reads were what the per-bag loop
// waited on. The few ray channels stay after the sampling (W_r sum a * w * r): projecting them
// first would write a whole [pixels, C] matrix for a 3-channel input.
//   1. per bag (parallel): the softmax, the corners (level, pixel, weight) and the mass;
//   2. the touched pixels of each level: a level mostly touched is projected whole, straight
//      from the channels-last backbone output; otherwise its touched rows are copied out;
//   3. Y_l = W_f x per pixel, a 1x1 convolution on oneDNN (faster here than the BLAS GEMM);
//   4. per bag (parallel): out = sum w * Y_l[pixel][head] + W_r,h sum w * r + b_h m, with the
//      next bag's rows prefetched.
// Unless `force`, step 2 first compares the two orders' costs and runs projattn_cpu instead where
// projecting would cost more (many touched pixels for few sampled corners).
struct CornerRef {
  int32_t pixel;  // level << kLevelShift | pixel of the level's V * h * w
  float weight;
};
constexpr int kLevelShift = 28;
// Projected rows x cf x C over sampled corners x cin above which projecting first costs more.
constexpr int64_t kProjectBreakEven = 20;
constexpr int32_t kPixelMask = (int32_t{1} << kLevelShift) - 1;

MVPD_SIMD_CLONES
int64_t projattn_refs(const ProjAttnCpu& k, int64_t b, float* a, CornerRef* corners, float* mass) {
  const int64_t FP = k.F * k.P;
  const int64_t vq = b / k.H, v = vq / k.Lq;
  bag_softmax(k.logits + b * FP, FP, a);
  int64_t n = 0;
  float m = 0;
  for (int64_t l = 0; l < k.F; ++l) {
    const int64_t h = k.h[l], w = k.w[l];
    const float fw = static_cast<float>(w), fh = static_cast<float>(h);
    const int64_t base = (l << kLevelShift) + v * h * w;
    const float* ref = k.reference + (vq * k.F + l) * 2;
    for (int64_t p = 0; p < k.P; ++p) {
      const float* off = k.offsets + ((b * k.F + l) * k.P + p) * 2;
      const float x = (ref[0] + off[0] / fw) * fw - 0.5f;
      const float y = (ref[1] + off[1] / fh) * fh - 0.5f;
      for_each_corner(x, y, w, h, a[l * k.P + p], [&](int64_t level_pixel, float wgt) {
        m += wgt;
        corners[n++] = {static_cast<int32_t>(base + level_pixel), wgt};
      });
    }
  }
  *mass = m;
  return n;
}

// The per-level inputs of phase 4: the projected rows Y_l [rows, C] and the pixel -> row map.
struct ProjectedLevels {
  c10::SmallVector<const float*, 4> y;
  c10::SmallVector<const int32_t*, 4> row_of;
  int64_t C;
  const float* wr;  // rayconv's ray part per head, [H, cr, D]
};

MVPD_SIMD_CLONES
void projattn_projected_sum(const ProjAttnCpu& k, const ProjectedLevels& pl, int64_t b,
                            const CornerRef* corners, int64_t n, float m, float* acc) {
  const int64_t vq = b / k.H, head = b % k.H, D = k.D, C = pl.C, cr = k.cr;
  // Two accumulators over the corners (one would make every corner wait for the last): acc
  // holds 2 * D floats.
  std::fill(acc, acc + 2 * D, 0.0f);
  float sr[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // cr <= 8 (checked by the caller)
  for (int64_t i = 0; i < n; ++i) {
    const float wgt = corners[i].weight;
    const int64_t l = corners[i].pixel >> kLevelShift, px = corners[i].pixel & kPixelMask;
    const float* r = pl.y[l] + static_cast<int64_t>(pl.row_of[l][px]) * C + head * D;
    float* a = acc + (i & 1) * D;
    for (int64_t d = 0; d < D; ++d) a[d] += wgt * r[d];
    if (cr > 0) {
      const float* ray = k.rays[l] + px * cr;
      for (int64_t c = 0; c < cr; ++c) sr[c] += wgt * ray[c];
    }
  }
  float* o = k.out + vq * k.H * D + head * D;
  const float* bh = k.bias + head * D;
  for (int64_t d = 0; d < D; ++d) o[d] = bh[d] * m + (acc[d] + acc[D + d]);
  const float* wr = pl.wr + head * cr * D;
  for (int64_t c = 0; c < cr; ++c)
    for (int64_t d = 0; d < D; ++d) o[d] += wr[c * D + d] * sr[c];
}

// V views; wf: rayconv's feature part as a [C, cf, 1, 1] channels-last convolution weight; wr:
// its ray part as [H, cr, D] (undefined without rays).
void projattn_cpu_projected(const ProjAttnCpu& k, int64_t bags, int64_t V, const at::Tensor& wf,
                            const at::Tensor& wr, bool force) {
  const int64_t F = k.F, most = 4 * k.F * k.P, C = wf.size(0), cf = k.cf;
  TORCH_CHECK(k.cr <= 8 && F <= 7,
              "the projected ProjAttn path takes at most 8 ray channels and 7 levels");
  auto corner_buf = at::empty({bags * most * 2}, at::kInt);  // CornerRef is 8 bytes
  auto counts_buf = at::empty({bags}, at::kLong);
  auto mass_buf = at::empty({bags}, at::kFloat);
  auto* corners = reinterpret_cast<CornerRef*>(corner_buf.data_ptr<int32_t>());
  auto* counts = counts_buf.data_ptr<int64_t>();
  auto* mass = mass_buf.data_ptr<float>();
  at::parallel_for(0, bags, 64, [&](int64_t b0, int64_t b1) {
    c10::SmallVector<float, 64> a(static_cast<std::size_t>(k.F * k.P));
    for (int64_t b = b0; b < b1; ++b)
      counts[b] = projattn_refs(k, b, a.data(), corners + b * most, &mass[b]);
  });

  ProjectedLevels pl;
  pl.C = C;
  pl.wr = wr.defined() ? wr.data_ptr<float>() : nullptr;
  c10::SmallVector<at::Tensor, 4> maps, ys;
  c10::SmallVector<int32_t*, 4> row_of;
  for (int64_t l = 0; l < F; ++l) {
    maps.push_back(at::zeros({V * k.h[l] * k.w[l]}, at::kInt));
    row_of.push_back(maps.back().data_ptr<int32_t>());
  }
  for (int64_t b = 0; b < bags; ++b)
    for (int64_t i = 0; i < counts[b]; ++i) {
      const int32_t c = corners[b * most + i].pixel;
      row_of[c >> kLevelShift][c & kPixelMask] = 1;
    }
  // The rows each level projects: all of a mostly touched level (copying a touched row out
  // costs about as much as projecting it), else the touched ones.
  c10::SmallVector<bool, 4> whole;
  int64_t projected = 0, sampled = 0;
  for (int64_t b = 0; b < bags; ++b) sampled += counts[b];
  for (int64_t l = 0; l < F; ++l) {
    const int64_t n = V * k.h[l] * k.w[l];
    int64_t touched = 0;
    for (int64_t i = 0; i < n; ++i) touched += row_of[l][i];
    whole.push_back(2 * touched > n);
    projected += whole.back() ? n : touched;
  }
  // Projecting costs cf * C multiply-adds per projected row (oneDNN), summing after the sampling
  // reads cin floats per sampled corner at scattered places. On dev-2c the demo model's layers
  // (ratio 3-14) ran faster projecting first, the r18-3view fixture's (ratio ~40, whole levels
  // for few corners) summing after: kProjectBreakEven lies between.
  if (!force && projected * cf * C > kProjectBreakEven * sampled * (cf + k.cr)) {
    projattn_cpu(k, bags);
    return;
  }
  for (int64_t l = 0; l < F; ++l) {
    const int64_t h = k.h[l], w = k.w[l], n = V * h * w;
    int32_t* map = row_of[l];
    at::Tensor y;
    if (whole[l]) {
      for (int64_t i = 0; i < n; ++i) map[i] = static_cast<int32_t>(i);
      // The float32 rows as the channels-last [V, cf, h, w] image they are (no copy).
      auto image = at::from_blob(const_cast<float*>(k.feats[l]), {V, cf, h, w},
                                 {h * w * cf, 1, w * cf, cf}, at::kFloat);
      y = at::conv2d(image, wf);  // [V, C, h, w] channels-last: pixel-major rows
    } else {
      int32_t next = 0;
      for (int64_t i = 0; i < n; ++i) map[i] = map[i] ? next++ : -1;
      // The touched rows as a [1, cf, next, 1] channels-last image for the same convolution.
      auto x = at::empty({1, next, 1, cf}, at::kFloat);
      float* dst = x.data_ptr<float>();
      const float* src = k.feats[l];
      at::parallel_for(0, n, 256, [&](int64_t i0, int64_t i1) {
        for (int64_t i = i0; i < i1; ++i)
          if (map[i] >= 0) std::copy_n(src + i * cf, cf, dst + map[i] * cf);
      });
      y = at::conv2d(x.permute({0, 3, 1, 2}), wf);
    }
    TORCH_CHECK(y.is_contiguous(at::MemoryFormat::ChannelsLast), "rayconv rows not pixel-major");
    pl.y.push_back(y.data_ptr<float>());
    pl.row_of.push_back(map);
    ys.push_back(std::move(y));
  }

  at::parallel_for(0, bags, 16, [&](int64_t b0, int64_t b1) {
    c10::SmallVector<float, 128> acc(static_cast<std::size_t>(2 * k.D));
    for (int64_t b = b0; b < b1; ++b) {
      if (b + 1 < b1) {
        const int64_t head = (b + 1) % k.H;
        const CornerRef* nc = corners + (b + 1) * most;
        for (int64_t i = 0; i < counts[b + 1]; ++i) {
          const int64_t l = nc[i].pixel >> kLevelShift, px = nc[i].pixel & kPixelMask;
          const char* r = reinterpret_cast<const char*>(
              pl.y[l] + static_cast<int64_t>(pl.row_of[l][px]) * C + head * k.D);
          for (int64_t byte = 0; byte < k.D * 4; byte += 64) __builtin_prefetch(r + byte);
        }
      }
      projattn_projected_sum(k, pl, b, corners + b * most, counts[b], mass[b], acc.data());
    }
  });
}

// The decoder's self-attention on the CPU (nn.MultiheadAttention's math after its input
// projections): per head and query, the scaled dot products with every key, their softmax and
// the weighted sum of the values, in one loop. ATen's bmm runs each of these tiny per-head
// products as its own BLAS call, which cost more than the arithmetic. qk: [Q, 2 C] rows (the
// query projection, then the key projection), v: [Q, C]; out: [Q, C].
MVPD_SIMD_CLONES
void self_attention_row(const float* qk, const float* v, const float* kt, int64_t Q, int64_t C,
                        int64_t hd, float scale, int64_t h, int64_t i, float* scores, float* acc,
                        float* out) {
  constexpr int64_t kLanes = 16;  // partial maxima and sums, so those reductions vectorise
  const float* q = qk + i * 2 * C + h * hd;
  const float* kth = kt + h * hd * Q;
  std::fill(scores, scores + Q, 0.0f);
  for (int64_t d = 0; d < hd; ++d) {
    const float qd = q[d] / scale;
    const float* kd = kth + d * Q;
    for (int64_t j = 0; j < Q; ++j) scores[j] += qd * kd[j];
  }
  float part[kLanes];
  std::fill(part, part + kLanes, scores[0]);
  int64_t j = 0;
  for (; j + kLanes <= Q; j += kLanes)
    for (int64_t l = 0; l < kLanes; ++l) part[l] = std::max(part[l], scores[j + l]);
  for (; j < Q; ++j) part[0] = std::max(part[0], scores[j]);
  float mx = part[0];
  for (int64_t l = 1; l < kLanes; ++l) mx = std::max(mx, part[l]);
  for (j = 0; j < Q; ++j) scores[j] = vector_exp(scores[j] - mx);
  std::fill(part, part + kLanes, 0.0f);
  for (j = 0; j + kLanes <= Q; j += kLanes)
    for (int64_t l = 0; l < kLanes; ++l) part[l] += scores[j + l];
  for (; j < Q; ++j) part[0] += scores[j];
  float sum = 0;
  for (int64_t l = 0; l < kLanes; ++l) sum += part[l];
  const float inv = 1.0f / sum;
  for (j = 0; j < Q; ++j) scores[j] *= inv;
  // Four independent accumulators over the keys: one would make every key wait for the last.
  std::fill(acc, acc + 4 * hd, 0.0f);
  for (j = 0; j + 4 <= Q; j += 4)
    for (int64_t u = 0; u < 4; ++u) {
      const float a = scores[j + u];
      const float* vj = v + (j + u) * C + h * hd;
      float* au = acc + u * hd;
      for (int64_t d = 0; d < hd; ++d) au[d] += a * vj[d];
    }
  for (; j < Q; ++j) {
    const float* vj = v + j * C + h * hd;
    for (int64_t d = 0; d < hd; ++d) acc[d] += scores[j] * vj[d];
  }
  float* o = out + i * C + h * hd;
  for (int64_t d = 0; d < hd; ++d)
    o[d] = (acc[d] + acc[hd + d]) + (acc[2 * hd + d] + acc[3 * hd + d]);
}

void self_attention_cpu(const float* qk, const float* v, int64_t Q, int64_t H, int64_t hd,
                        float scale, float* out) {
  const int64_t C = H * hd;
  // The keys per head transposed, [H, hd, Q], so the dot products run along the keys.
  auto kt_buf = at::empty({H * hd * Q}, at::kFloat);
  float* kt = kt_buf.data_ptr<float>();
  for (int64_t j = 0; j < Q; ++j)
    for (int64_t c = 0; c < C; ++c) kt[c * Q + j] = qk[j * 2 * C + C + c];
  at::parallel_for(0, H * Q, 16, [&](int64_t r0, int64_t r1) {
    c10::SmallVector<float, 512> scores(static_cast<std::size_t>(Q));
    c10::SmallVector<float, 256> acc(static_cast<std::size_t>(4 * hd));
    for (int64_t r = r0; r < r1; ++r)
      self_attention_row(qk, v, kt, Q, C, hd, scale, r / Q, r % Q, scores.data(), acc.data(), out);
  });
}

// The decoder layer's camera projection of the current 3-D estimates on the CPU: the float32
// arithmetic of the ATen path below (lib/utils/cameras.py project_pose, then the crop's affine
// and the level scaling), in one loop over views and queries instead of ~45 small tensor
// operations per layer. ref_mm: [Q, 3] world mm. Out: px [V, Q, 2] image pixels, inside [V, Q],
// levels [V, Q, F, 2] normalised per level.
void project_references_cpu(const std::vector<ViewInput>& views, const float* ref_mm, int64_t Q,
                            float image_w, float image_h, c10::ArrayRef<int64_t> level_h,
                            c10::ArrayRef<int64_t> level_w, float* px, bool* inside,
                            float* levels) {
  const int64_t V = static_cast<int64_t>(views.size());
  const int64_t F = static_cast<int64_t>(level_h.size());
  float max_wh = 0;
  for (const auto& view : views)
    max_wh = std::max(
        {max_wh, static_cast<float>(view.camera.width), static_cast<float>(view.camera.height)});
  for (int64_t v = 0; v < V; ++v) {
    const auto& cam = views[static_cast<std::size_t>(v)].camera;
    const auto& aff = views[static_cast<std::size_t>(v)].affine;
    float R[3][3], T[3], A[6];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R[r][c] = static_cast<float>(cam.R[r][c]);
    for (int i = 0; i < 3; ++i) T[i] = static_cast<float>(cam.T[i]);
    for (int i = 0; i < 6; ++i) A[i] = static_cast<float>(aff[i]);
    const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
    const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
    const float k0 = static_cast<float>(cam.k[0]), k1 = static_cast<float>(cam.k[1]),
                k2 = static_cast<float>(cam.k[2]);
    const float p0 = static_cast<float>(cam.p[0]), p1 = static_cast<float>(cam.p[1]);
    const float width = static_cast<float>(cam.width), height = static_cast<float>(cam.height);
    for (int64_t q = 0; q < Q; ++q) {
      const float* X = ref_mm + 3 * q;
      const float d0 = X[0] - T[0], d1 = X[1] - T[1], d2 = X[2] - T[2];
      const float xc0 = R[0][0] * d0 + R[0][1] * d1 + R[0][2] * d2;
      const float xc1 = R[1][0] * d0 + R[1][1] * d1 + R[1][2] * d2;
      const float xc2 = R[2][0] * d0 + R[2][1] * d1 + R[2][2] * d2;
      const float z = xc2 + 1e-5f;
      float y0 = xc0 / z, y1 = xc1 / z;
      const float r2 = y0 * y0 + y1 * y1;
      const float r4 = r2 * r2, r6 = r4 * r2;
      const float radial = 1 + (k0 * r2 + k1 * r4 + k2 * r6);
      const float tan = p0 * y1 + p1 * y0;
      const float corr = radial + 2 * tan;
      const float u0 = y0 * corr + p1 * r2, u1 = y1 * corr + p0 * r2;
      const float px0 = fx * u0 + cx, px1 = fy * u1 + cy;
      const int64_t vq = v * Q + q;
      px[2 * vq] = px0;
      px[2 * vq + 1] = px1;
      inside[vq] = px0 >= 0 && px1 >= 0 && px0 < width && px1 < height;
      const float c0 = std::min(std::max(px0, -1.0f), max_wh);
      const float c1 = std::min(std::max(px1, -1.0f), max_wh);
      const float n0 = (c0 * A[0] + c1 * A[1] + A[2]) / image_w;
      const float n1 = (c0 * A[3] + c1 * A[4] + A[5]) / image_h;
      for (int64_t l = 0; l < F; ++l) {
        const float lw = static_cast<float>(level_w[l]), lh = static_cast<float>(level_h[l]);
        levels[(vq * F + l) * 2] = n0 * lw / (lw - 1);
        levels[(vq * F + l) * 2 + 1] = n1 * lh / (lh - 1);
      }
    }
  }
}

at::Tensor inverse_sigmoid(const at::Tensor& x, double eps = 1e-5) {
  auto y = x.clamp(0, 1);
  auto x1 = y.clamp_min(eps);
  auto x2 = (1 - y).clamp_min(eps);
  return at::log(x1 / x2);
}

struct ResNetSpec {
  bool bottleneck;
  std::array<int, 4> blocks;
};

ResNetSpec resnet_spec(int layers) {
  switch (layers) {
    case 18:
      return {false, {2, 2, 2, 2}};
    case 34:
      return {false, {3, 4, 6, 3}};
    case 50:
      return {true, {3, 4, 6, 3}};
    case 101:
      return {true, {3, 4, 23, 3}};
    default:
      return {true, {3, 8, 36, 3}};
  }
}

}  // namespace

bool cpu_has_avx512_bf16() {
  static const bool has = [] {
    std::FILE* f = std::fopen("/proc/cpuinfo", "re");
    if (f == nullptr) return false;
    // The first "flags" line is enough: the kernel lists the same flags for every core.
    char line[8192];
    bool found = false;
    while (std::fgets(line, sizeof line, f) != nullptr) {
      if (std::strncmp(line, "flags", 5) != 0) continue;
      found = std::strstr(line, " avx512_bf16") != nullptr;
      break;
    }
    std::fclose(f);
    return found;
  }();
  return has;
}

Result<MvPNetwork> MvPNetwork::create(const ModelConfig& config, const TensorDict& weights,
                                      const std::string& checkpoint_path, at::Device device,
                                      BackbonePrecision precision) {
  MVPD_TRY(config.validate());
  MVPD_TRY(validate_state_dict(weights, config, checkpoint_path));
  if (precision == BackbonePrecision::kFloat16 && !device.is_cuda())
    return make_error(ErrorCode::kInvalidInput, "half precision is only supported on CUDA");
  if (precision == BackbonePrecision::kBFloat16 && device.is_cpu() && !cpu_has_avx512_bf16())
    return make_error(ErrorCode::kInvalidInput,
                      "bfloat16 on the CPU needs the AVX512_BF16 instructions, which this CPU "
                      "lacks (float32 is faster here)");
  MvPNetwork net;
  net.config_ = config;
  net.device_ = device;
  net.backbone_dtype_ = precision == BackbonePrecision::kFloat16    ? at::kHalf
                        : precision == BackbonePrecision::kBFloat16 ? at::kBFloat16
                                                                    : at::kFloat;
  net.backbone_low_ = net.backbone_dtype_ != at::kFloat;
  net.channels_last_ = device.is_cpu();
  const auto fast_format =
      net.channels_last_ ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  for (const auto& spec : official_state_dict_layout(config)) {
    if (!spec.used || spec.name.rfind("decoder.pose_embed.", 0) == 0) continue;
    at::Tensor t = weights.find(spec.name)->to(device, at::kFloat).contiguous();
    if (net.backbone_low_ && spec.name.rfind("backbone.", 0) == 0)
      net.low_weights_[spec.name] = t.to(net.backbone_dtype_);
    net.weights_[spec.name] = std::move(t);
  }
  // PoseResNet's 2-D head, which official_state_dict_layout marks unused (the MvP graph leaves
  // it out): kept when the checkpoint has it and it gives one heatmap per output joint.
  {
    const std::string bn =
        "backbone.deconv_layers." +
        std::to_string(3 * (static_cast<int>(config.deconv_kernels.size()) - 1) + 1);
    const std::vector<std::string> head = {bn + ".weight",
                                           bn + ".bias",
                                           bn + ".running_mean",
                                           bn + ".running_var",
                                           "backbone.final_layer.weight",
                                           "backbone.final_layer.bias"};
    bool all = !config.deconv_kernels.empty();
    for (const auto& n : head) all = all && weights.find(n) != nullptr;
    if (all && weights.find("backbone.final_layer.weight")->size(0) == config.output_joints()) {
      std::vector<at::Tensor> t;
      for (const auto& n : head) t.push_back(weights.find(n)->to(device, at::kFloat).contiguous());
      net.head_bn_weight_ = t[0];
      net.head_bn_bias_ = t[1];
      net.head_bn_mean_ = t[2];
      net.head_bn_var_ = t[3];
      net.head_weight_ = t[4];
      net.head_bias_ = t[5];
      net.heatmap_head_ = true;
    }
  }
  // Fold each inference-mode BatchNorm into the convolution before it (fast path only).
  auto fold = [&](const std::string& conv, const std::string& bn) {
    const auto& wt = net.weights_.at(conv);
    auto scale =
        net.weights_.at(bn + ".weight") / at::sqrt(net.weights_.at(bn + ".running_var") + 1e-5);
    auto bias = net.weights_.at(bn + ".bias") - net.weights_.at(bn + ".running_mean") * scale;
    auto folded = (wt * scale.view({-1, 1, 1, 1})).to(net.backbone_dtype_).contiguous(fast_format);
    net.folded_[conv] = {folded, bias.to(net.backbone_dtype_)};
  };
  fold("backbone.conv1.weight", "backbone.bn1");
  const auto spec = resnet_spec(config.resnet_layers);
  for (int stage = 0; stage < 4; ++stage)
    for (int b = 0; b < spec.blocks[stage]; ++b) {
      const std::string p = "backbone.layer" + std::to_string(stage + 1) + "." + std::to_string(b);
      const int convs = spec.bottleneck ? 3 : 2;
      for (int k = 1; k <= convs; ++k)
        fold(p + ".conv" + std::to_string(k) + ".weight", p + ".bn" + std::to_string(k));
      if (net.weights_.count(p + ".downsample.0.weight"))
        fold(p + ".downsample.0.weight", p + ".downsample.1");
    }
  for (std::size_t i = 0; i < config.deconv_kernels.size(); ++i) {
    if (config.deconv_kernels[i] != 4) continue;
    const std::string name = "backbone.deconv_layers." + std::to_string(3 * i) + ".weight";
    const at::Tensor& wt = net.weights_.at(name);  // [Cin, Cout, 4, 4]
    // Output row 2m + r takes input rows (m - 1, m) for r = 0 and (m, m + 1) for r = 1 with
    // kernel rows (3, 1) and (2, 0): tap t of phase r is kernel row 3 - r - 2t (same for columns).
    std::vector<at::Tensor> phases;
    for (int ry = 0; ry < 2; ++ry)
      for (int rx = 0; rx < 2; ++rx) {
        auto rows = at::tensor(std::vector<int64_t>{3 - ry, 1 - ry}, at::kLong).to(device);
        auto cols = at::tensor(std::vector<int64_t>{3 - rx, 1 - rx}, at::kLong).to(device);
        phases.push_back(wt.index_select(2, rows).index_select(3, cols).transpose(0, 1));
      }
    at::Tensor poly = at::cat(phases, 0).contiguous();  // [4 * Cout, Cin, 2, 2]
    net.polyphase_[name] = poly.to(net.backbone_dtype_).contiguous(fast_format);
  }
  for (int l = 0; l < config.num_decoder_layers; ++l) {
    const auto it =
        net.weights_.find("decoder.layers." + std::to_string(l) + ".proj_attn.rayconv.weight");
    if (it == net.weights_.end() || config.nhead <= 0 || it->second.size(0) % config.nhead != 0) {
      net.rayconv_by_head_.clear();
      net.rayconv_f_.clear();
      net.rayconv_r_.clear();
      break;
    }
    const int64_t H = config.nhead, D = it->second.size(0) / H, cin = it->second.size(1);
    net.rayconv_by_head_.push_back(
        it->second.to(at::kFloat).view({H, D, cin}).transpose(1, 2).contiguous());
    const int64_t cf = config.d_model, cr = cin - cf;
    auto rw = it->second.to(at::kFloat);
    net.rayconv_f_.push_back(
        rw.narrow(1, 0, cf).reshape({H * D, cf, 1, 1}).contiguous(at::MemoryFormat::ChannelsLast));
    net.rayconv_r_.push_back(
        cr > 0 ? rw.narrow(1, cf, cr).view({H, D, cr}).transpose(1, 2).contiguous() : at::Tensor());
  }
  return net;
}

const at::Tensor& MvPNetwork::w(std::string_view a, std::string_view b, std::string_view c) const {
  return at_part(weights_, a, b, c);
}

at::Tensor MvPNetwork::linear(const at::Tensor& x, std::string_view name,
                              std::string_view sub) const {
  return dense(x, w(name, sub, ".weight"), w(name, sub, ".bias"));
}

// On the CPU fast path a linear layer is a 1x1 convolution over its rows as one channels-last
// [1, in, rows, 1] image (no copy), which oneDNN runs about twice as fast as the BLAS GEMM
// behind at::linear for the decoder's shapes; the same sums in another order. LibTorch sends a
// single image of at most 20480 values to its slow convolution instead of oneDNN, so those stay
// at::linear.
at::Tensor MvPNetwork::dense(const at::Tensor& x, const at::Tensor& weight,
                             const at::Tensor& bias) const {
  const int64_t cin = weight.size(1), cout = weight.size(0);
  if (literal_ || !fused_cpu_ || !x.device().is_cpu() || x.scalar_type() != at::kFloat ||
      !weight.is_contiguous() || x.numel() <= 20480)
    return at::linear(x, weight, bias);
  auto rows = x.reshape({-1, cin}).contiguous();
  const int64_t n = rows.size(0);
  auto y = at::conv2d(rows.view({1, n, 1, cin}).permute({0, 3, 1, 2}),
                      weight.view({cout, cin, 1, 1}), bias);
  TORCH_CHECK(y.is_contiguous(at::MemoryFormat::ChannelsLast), "1x1 convolution not channels-last");
  c10::SmallVector<int64_t, 6> shape(x.sizes().begin(), x.sizes().end());
  shape.back() = cout;
  return y.permute({0, 2, 3, 1}).view(shape);
}

at::Tensor MvPNetwork::batch_norm(const at::Tensor& x, std::string_view name,
                                  std::string_view sub) const {
  const auto& m = backbone_weights();
  return at::batch_norm(x, at_part(m, name, sub, ".weight"), at_part(m, name, sub, ".bias"),
                        at_part(m, name, sub, ".running_mean"),
                        at_part(m, name, sub, ".running_var"),
                        /*training=*/bn_training_, 0.1, 1e-5, /*cudnn_enabled=*/true);
}

at::Tensor MvPNetwork::activation(const at::Tensor& x) const {
  return config_.activation == "gelu" ? at::gelu(x) : at::relu(x);
}

void MvPNetwork::seed_dropout(std::uint64_t seed) {
  dropout_gen_ = at::make_generator<at::CPUGeneratorImpl>(seed);
}

// nn.Dropout in train mode: zero with probability p, scale the rest by 1 / (1 - p).
at::Tensor MvPNetwork::dropout(const at::Tensor& x) const {
  if (dropout_ <= 0) return x;
  if (!dropout_gen_.defined()) dropout_gen_ = at::make_generator<at::CPUGeneratorImpl>(0);
  auto keep = at::empty(x.sizes(), at::TensorOptions().dtype(at::kFloat));
  keep.bernoulli_(1.0 - dropout_, dropout_gen_);
  keep.div_(1.0 - dropout_);
  return x * keep.to(x.device(), x.scalar_type());
}

at::Tensor MvPNetwork::mlp(const at::Tensor& x, std::string_view name) const {
  at::Tensor y = x;
  for (int i = 0; i < config_.pose_embed_layer; ++i) {
    y = linear(y, name, NamePrefix().add(".layers.").add(i));
    if (i < config_.pose_embed_layer - 1) y = at::relu(y);
  }
  return y;
}

// lib/models/pose_resnet.py PoseResNet.forward; the decoder consumes the raw ConvTranspose2d
// outputs (before their BatchNorm + ReLU), reversed.
namespace {

std::vector<at::Tensor> select_levels(const std::vector<at::Tensor>& raw,
                                      const std::vector<int>& use_feat_level) {
  const int n = static_cast<int>(raw.size());
  std::vector<at::Tensor> levels;
  levels.reserve(use_feat_level.size());
  for (int i = 0; i < n; ++i)
    for (int l : use_feat_level)
      if (l == i) levels.push_back(raw[i].to(at::kFloat));
  std::reverse(levels.begin(), levels.end());
  return levels;
}

}  // namespace

std::vector<at::Tensor> MvPNetwork::backbone(const at::Tensor& images) const {
  return select_levels(backbone_deconvs(images), config_.use_feat_level);
}

std::vector<at::Tensor> MvPNetwork::backbone(const at::Tensor& images, at::Tensor& heatmaps) const {
  TORCH_CHECK(heatmap_head_, "the checkpoint has no 2-D heatmap head");
  std::vector<at::Tensor> raw = backbone_deconvs(images);
  auto x = at::batch_norm(raw.back().to(at::kFloat), head_bn_weight_, head_bn_bias_, head_bn_mean_,
                          head_bn_var_, /*training=*/false, 0.1, 1e-5, /*cudnn_enabled=*/true)
               .relu_();
  heatmaps = at::conv2d(x, head_weight_, head_bias_, 1, head_weight_.size(2) / 2).contiguous();
  return select_levels(raw, config_.use_feat_level);
}

at::Tensor MvPNetwork::conv_bn(const at::Tensor& x, std::string_view prefix, std::string_view conv,
                               std::string_view bn, int64_t stride, int64_t pad) const {
  if (!literal_ && !bn_training_) {
    const auto& f = at_part(folded_, prefix, conv);
    return at::conv2d(x, f.first, f.second, stride, pad);
  }
  return batch_norm(at::conv2d(x, at_part(backbone_weights(), prefix, conv), {}, stride, pad),
                    prefix, bn);
}

std::vector<at::Tensor> MvPNetwork::backbone_deconvs(const at::Tensor& images) const {
  const auto& m = backbone_weights();
  const bool fast = !literal_ && !bn_training_;
  at::Tensor x = backbone_low_ ? images.to(backbone_dtype_) : images;
  if (fast && channels_last_) x = x.contiguous(at::MemoryFormat::ChannelsLast);
  // In-place ReLU and residual add on the fast path: the same values without a fresh
  // activation-sized allocation per operation (autograd needs the out-of-place ones).
  auto relu = [&](at::Tensor t) { return fast ? t.relu_() : at::relu(t); };
  x = relu(conv_bn(x, "backbone", ".conv1.weight", ".bn1", 2, 3));
  x = at::max_pool2d(x, 3, 2, 1);
  const auto spec = resnet_spec(config_.resnet_layers);
  for (int stage = 0; stage < 4; ++stage) {
    for (int b = 0; b < spec.blocks[stage]; ++b) {
      const NamePrefix p = NamePrefix().add("backbone.layer").add(stage + 1).add(".").add(b);
      const int64_t stride = (stage > 0 && b == 0) ? 2 : 1;
      at::Tensor out;
      if (spec.bottleneck) {
        out = relu(conv_bn(x, p, ".conv1.weight", ".bn1", 1, 0));
        out = relu(conv_bn(out, p, ".conv2.weight", ".bn2", stride, 1));
        out = conv_bn(out, p, ".conv3.weight", ".bn3", 1, 0);
      } else {
        out = relu(conv_bn(x, p, ".conv1.weight", ".bn1", stride, 1));
        out = conv_bn(out, p, ".conv2.weight", ".bn2", 1, 1);
      }
      at::Tensor residual = x;
      if (find_part(m, p, ".downsample.0.weight") != m.end())
        residual = conv_bn(x, p, ".downsample.0.weight", ".downsample.1", stride, 0);
      x = fast ? out.add_(residual).relu_() : at::relu(out + residual);
    }
  }
  std::vector<at::Tensor> raw;
  raw.reserve(config_.deconv_kernels.size());
  const int n = static_cast<int>(config_.deconv_kernels.size());
  for (int i = 0; i < n; ++i) {
    const int k = config_.deconv_kernels[i];
    const int64_t padding = k == 2 ? 0 : 1;
    const int64_t output_padding = k == 3 ? 1 : 0;
    const NamePrefix p = NamePrefix().add("backbone.deconv_layers.").add(3 * i);
    at::Tensor bias;
    if (config_.deconv_with_bias) bias = at_part(m, p, ".bias");
    at::Tensor y;
    auto poly = find_part(polyphase_, p, ".weight");
    if (!literal_ && poly != polyphase_.end()) {
      const int64_t B = x.size(0), H = x.size(2), W = x.size(3);
      const int64_t C = poly->second.size(0) / 4;
      auto z = at::conv2d(x, poly->second, {}, 1, 1);  // [B, 4C, H + 1, W + 1]
      // Interleave the four phases on the pixel-major view of z: y comes out channels-last
      // (free for the decoder's pixel-major rows); its values do not depend on the layout.
      auto zn = z.permute({0, 2, 3, 1});  // [B, H + 1, W + 1, 4C]
      c10::SmallVector<at::Tensor, 2> rows;
      for (int64_t ry = 0; ry < 2; ++ry) {
        c10::SmallVector<at::Tensor, 2> cols;
        for (int64_t rx = 0; rx < 2; ++rx)
          cols.push_back(zn.slice(3, (2 * ry + rx) * C, (2 * ry + rx + 1) * C)
                             .slice(1, ry, ry + H)
                             .slice(2, rx, rx + W));
        rows.push_back(at::stack(cols, 3));  // [B, H, W, 2, C]
      }
      y = at::stack(rows, 2).reshape({B, 2 * H, 2 * W, C}).permute({0, 3, 1, 2});
      if (bias.defined()) y = y + bias.view({1, -1, 1, 1});
    } else {
      y = at::conv_transpose2d(x, at_part(m, p, ".weight"), bias, 2, padding, output_padding);
    }
    raw.push_back(y);
    if (i + 1 < n)
      x = relu(batch_norm(y, NamePrefix().add("backbone.deconv_layers.").add(3 * i + 1)));
  }
  return raw;
}

// position_encoding.py get_rays_new / get_2d_coords. Rays are computed exactly in float64
// (normalize(R^T K_l^-1 [i, j, 1]), K_l = affine @ K with rows 0-1 scaled by W_l / IMAGE_W per
// level); the official float32 formula differs only by its ~2e-4 cancellation noise.
std::vector<at::Tensor> MvPNetwork::camera_embeddings(const std::vector<at::Tensor>& features,
                                                      const std::vector<ViewInput>& views) const {
  std::vector<at::Tensor> out;
  out.reserve(features.size());
  const auto& mode = config_.projattn_posembed_mode;
  if (mode == "ablation_not_use_rayconv") return out;
  const int64_t V = static_cast<int64_t>(views.size());
  for (const auto& f : features) {
    const int64_t h = f.size(2), wd = f.size(3);
    if (mode == "use_2d_coordconv") {
      auto i = at::linspace(0, wd - 1, wd, at::kFloat) / static_cast<double>(wd);
      auto j = at::linspace(0, h - 1, h, at::kFloat) / static_cast<double>(h);
      auto grid = at::stack({i.unsqueeze(0).expand({h, wd}), j.unsqueeze(1).expand({h, wd})}, -1);
      out.push_back(grid.unsqueeze(0).expand({V, h, wd, 2}).contiguous().to(device_));
      continue;
    }
    const double ratio = static_cast<double>(wd) / config_.image_width;
    auto rays = at::empty({V, h, wd, 3}, at::kDouble);
    auto acc = rays.accessor<double, 4>();
    for (int64_t v = 0; v < V; ++v) {
      const auto& cam = views[v].camera;
      const auto& A = views[v].affine;
      // K_crop = [A; 0 0 1] @ K, K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
      const double m00 = A[0] * cam.fx, m01 = A[1] * cam.fy,
                   m02 = A[0] * cam.cx + A[1] * cam.cy + A[2];
      const double m10 = A[3] * cam.fx, m11 = A[4] * cam.fy,
                   m12 = A[3] * cam.cx + A[4] * cam.cy + A[5];
      const double a = m00 * ratio, b = m01 * ratio, c = m02 * ratio;
      const double d = m10 * ratio, e = m11 * ratio, g = m12 * ratio;
      const double det = a * e - b * d;
      for (int64_t y = 0; y < h; ++y)
        for (int64_t x = 0; x < wd; ++x) {
          const double u = x - c, q = y - g;
          const double xc = (e * u - b * q) / det, yc = (a * q - d * u) / det;
          double r[3];
          for (int k = 0; k < 3; ++k) r[k] = cam.R[0][k] * xc + cam.R[1][k] * yc + cam.R[2][k];
          const double n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
          for (int k = 0; k < 3; ++k) acc[v][y][x][k] = r[k] / n;
        }
    }
    out.push_back(rays.to(at::kFloat).to(device_));
  }
  return out;
}

at::Tensor MvPNetwork::to_mm(const at::Tensor& normalized) const {
  auto opts = normalized.options();
  c10::SmallVector<float, 4> size_v(config_.space_size.begin(), config_.space_size.end());
  c10::SmallVector<float, 4> center_v(config_.space_center.begin(), config_.space_center.end());
  auto size = at::tensor(c10::ArrayRef<float>(size_v), opts);
  auto center = at::tensor(c10::ArrayRef<float>(center_v), opts);
  return normalized * size + center - size / 2.0;
}

// ms_deform_attn-style core of ProjAttn (lib/models/ops/modules/projattn.py). The official CUDA
// kernel equals bilinear grid_sample (zeros, align_corners=False) at 2 * loc - 1.
at::Tensor MvPNetwork::projective_attention(int layer, const at::Tensor& query,
                                            const at::Tensor& reference,
                                            const std::vector<at::Tensor>& features,
                                            const std::vector<at::Tensor>& rays,
                                            const SampleRows& rows) const {
  const NamePrefix p = NamePrefix().add("decoder.layers.").add(layer).add(".proj_attn");
  const int64_t V = query.size(0), Lq = query.size(1), C = query.size(2);
  const int64_t H = config_.nhead, P = config_.dec_n_points, D = C / H;
  const int64_t F = static_cast<int64_t>(features.size());

  // Bilinear sampling (zeros outside, align_corners=False) of level l at normalised locations
  // loc [V, ..., 2] in [0, 1] as one weighted bag of four pixel-major rows per location, scaled
  // by `scale` [V, ...] (or 1): the indices into rows.features[l] and the weights, both
  // [V, ..., 4]. The same arithmetic as grid_sample at 2 * loc - 1.
  const auto long_opts = at::TensorOptions().dtype(at::kLong).device(query.device());
  auto corners = [&](int64_t l, const at::Tensor& loc, const at::Tensor& scale) {
    const int64_t h = features[l].size(2), wd = features[l].size(3);
    auto x = (loc.select(-1, 0) * static_cast<double>(wd) - 0.5).clamp(-2, wd + 1);
    auto y = (loc.select(-1, 1) * static_cast<double>(h) - 0.5).clamp(-2, h + 1);
    auto x0 = x.floor(), y0 = y.floor();
    auto fx = x - x0, fy = y - y0;
    auto xi = x0.to(at::kLong), yi = y0.to(at::kLong);
    std::vector<int64_t> base_shape(static_cast<std::size_t>(loc.dim() - 1), 1);
    base_shape[0] = V;
    auto view_base = (at::arange(V, long_opts) * (h * wd)).view(base_shape);
    std::vector<at::Tensor> idx, wgt;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        auto cx = xi + dx, cy = yi + dy;
        auto valid = (cx >= 0) & (cx < wd) & (cy >= 0) & (cy < h);
        auto w4 = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * valid.to(fx.scalar_type());
        if (scale.defined()) w4 = w4 * scale;
        idx.push_back(view_base + cy.clamp(0, h - 1) * wd + cx.clamp(0, wd - 1));
        wgt.push_back(w4);
      }
    return std::make_pair(at::stack(idx, -1), at::stack(wgt, -1));
  };
  auto bag_sum = [](const at::Tensor& rows, const at::Tensor& idx, const at::Tensor& wgt,
                    int64_t bag) {
    auto flat_idx = idx.reshape({-1});
    auto offsets = at::arange(0, flat_idx.numel(), bag, flat_idx.options());
    return std::get<0>(at::embedding_bag(rows, flat_idx, offsets, false, /*mode sum*/ 0, false,
                                         wgt.reshape({-1}).contiguous()));
  };

  // The fused CPU gathers need float32 rows; other devices and types take the ATen ops.
  const bool cpu_kernels = rows.fused;
  c10::SmallVector<int64_t, 8> level_h, level_w;
  for (const auto& f : features) {
    level_h.push_back(f.size(2));
    level_w.push_back(f.size(3));
  }
  at::Tensor x;  // [V, Lq, F, C]: the query plus the features at the reference points
  if (cpu_kernels && rows.features[0].size(1) == C && (query.stride(0) == 0 || V == 1)) {
    auto ref = reference.contiguous();
    auto q0 = query.select(0, 0).contiguous();  // query is [Lq, C] expanded over the views
    x = at::empty({V, Lq, F, C}, query.options());
    c10::SmallVector<const float*, 8> level_rows;
    for (const auto& r : rows.features) level_rows.push_back(r.data_ptr<float>());
    reference_features_cpu(level_rows, level_h, level_w, ref.data_ptr<float>(),
                           q0.data_ptr<float>(), V, Lq, C, x.data_ptr<float>());
  }
  auto sample_grid = x.defined() ? at::Tensor() : at::clamp(reference * 2.0 - 1.0, -1.1, 1.1);
  c10::SmallVector<at::Tensor, 8> ref_feats, flat_feats, flat_rays;
  for (int64_t l = 0; l < F && !x.defined(); ++l) {
    if (literal_) {
      auto g = sample_grid.slice(2, l, l + 1);  // [V, Lq, 1, 2]
      ref_feats.push_back(
          at::grid_sampler(features[l], g, 0, 0, false).squeeze(-1).permute({0, 2, 1}));
      flat_feats.push_back(features[l].flatten(2));
      if (!rays.empty()) flat_rays.push_back(rays[l].flatten(1, 2));
    } else {
      // grid_sample's CPU kernel walks all C channels per point with strided loads; a bag
      // of 4 contiguous rows per point is several times faster and the same arithmetic.
      auto loc = ((sample_grid.select(2, l) + 1) * 0.5).contiguous();  // [V, Lq, 2]
      at::Tensor sampled;
      if (cpu_kernels) {
        sampled = at::empty({V * Lq, rows.features[l].size(1)}, query.options());
        gather_bags_cpu(rows.features[l], level_h[l], level_w[l], loc.data_ptr<float>(), nullptr,
                        V * Lq, Lq, 1, sampled.data_ptr<float>(), nullptr);
      } else {
        auto [idx, wgt] = corners(l, loc, at::Tensor());
        sampled = bag_sum(rows.features[l], idx, wgt, 4);
      }
      ref_feats.push_back(sampled.view({V, Lq, -1}).slice(2, 0, C));
    }
  }
  if (!x.defined()) x = at::stack(ref_feats, 2) + query.unsqueeze(2);
  // The official views reinterpret the [.., F, H*1*P*2] linear output as (H, F, P, 2): the level
  // and head axes of the flat memory are scrambled because num_feature_levels is 1 in the config.
  auto offsets_flat = linear(x, p, ".sampling_offsets");
  auto logits_flat = linear(x, p, ".attention_weights");
  if (cpu_kernels) {
    // decode() fuses only when every layer's rayconv_by_head_ fits these rows.
    const auto& wt = rayconv_by_head_[static_cast<std::size_t>(layer)];  // [H, cin, D]
    auto ref = reference.contiguous();
    auto offs = offsets_flat.contiguous();
    auto lgt = logits_flat.contiguous();
    auto output = at::empty({V, Lq, H * D}, query.options());
    ProjAttnCpu k;
    for (const auto& r : rows.features) k.feats.push_back(r.data_ptr<float>());
    for (const auto& r : rows.rays) k.rays.push_back(r.data_ptr<float>());
    k.h = level_h;
    k.w = level_w;
    k.reference = ref.data_ptr<float>();
    k.offsets = offs.data_ptr<float>();
    k.logits = lgt.data_ptr<float>();
    k.wt = wt.data_ptr<float>();
    k.bias = w(p, ".rayconv.bias").data_ptr<float>();
    k.Lq = Lq;
    k.H = H;
    k.F = F;
    k.P = P;
    k.D = D;
    k.cf = rows.features[0].size(1);
    k.cr = rows.rays.empty() ? 0 : rows.rays[0].size(1);
    k.out = output.data_ptr<float>();
    // The projected path packs (level, pixel) into 31 bits and sums at most 8 ray channels.
    int64_t level_pixels = 0;
    for (int64_t l = 0; l < F; ++l)
      level_pixels = std::max(level_pixels, V * level_h[l] * level_w[l]);
    const bool packable = F <= 7 && level_pixels <= kPixelMask && k.cr <= 8 &&
                          static_cast<int64_t>(rayconv_f_.size()) > layer;
    if (rayconv_order_ == RayconvOrder::kAfterSampling || !packable)
      projattn_cpu(k, V * Lq * H);
    else
      projattn_cpu_projected(k, V * Lq * H, V, rayconv_f_[static_cast<std::size_t>(layer)],
                             rayconv_r_[static_cast<std::size_t>(layer)],
                             rayconv_order_ == RayconvOrder::kBeforeSampling);
    return linear(output, p, ".output_proj");
  }
  auto offsets = offsets_flat.view({V, Lq, H, F, P, 2});
  auto weights = logits_flat.view({V, Lq, H, F * P});
  weights = at::softmax(weights, -1).view({V, Lq, H, F, P});

  c10::SmallVector<float, 16> norm;
  for (const auto& f : features) {
    norm.push_back(static_cast<float>(f.size(3)));
    norm.push_back(static_cast<float>(f.size(2)));
  }
  auto normalizer =
      at::tensor(c10::ArrayRef<float>(norm), query.options()).view({1, 1, 1, F, 1, 2});
  auto locations = reference.unsqueeze(2).unsqueeze(4) + offsets / normalizer;  // [V,Lq,H,F,P,2]
  auto grids = 2 * locations - 1;

  at::Tensor output;
  if (literal_) {
    at::Tensor input_flatten = at::cat(flat_feats, -1).permute({0, 2, 1});
    if (!rays.empty()) input_flatten = at::cat({input_flatten, at::cat(flat_rays, 1)}, -1);
    const int64_t len_in = input_flatten.size(1);
    at::Tensor value = linear(input_flatten, p, ".rayconv").view({V, len_in, H, D});
    std::vector<at::Tensor> sampled;
    int64_t start = 0;
    for (int64_t l = 0; l < F; ++l) {
      const int64_t h = features[l].size(2), wd = features[l].size(3);
      auto value_l = value.slice(1, start, start + h * wd)
                         .flatten(2)
                         .transpose(1, 2)
                         .reshape({V * H, D, h, wd});
      auto grid_l = grids.select(3, l).transpose(1, 2).flatten(0, 1);     // [V*H, Lq, P, 2]
      sampled.push_back(at::grid_sampler(value_l, grid_l, 0, 0, false));  // [V*H, D, Lq, P]
      start += h * wd;
    }
    auto attn = weights.transpose(1, 2).reshape({V * H, 1, Lq, F * P});
    output = (at::stack(sampled, -2).flatten(-2) * attn).sum(-1).view({V, H * D, Lq});
    output = output.transpose(1, 2).contiguous();
  } else {
    // Bilinear sampling (zeros outside) is linear, so gather [feature, ray] first and apply
    // rayconv to the attention-weighted sum: sum a * (W x + b) = W (sum a x) + b (sum a).
    // The bilinear corners of every point of a level are one weighted bag per (view, query,
    // head) over that level's pixel-major rows; the levels' bags add up.
    at::Tensor xs, ones;
    for (int64_t l = 0; l < F; ++l) {
      auto [idx, wgt] = corners(l, locations.select(3, l), weights.select(3, l));  // [V,Lq,H,P,4]
      auto part = bag_sum(rows.features[l], idx, wgt, P * 4);                      // [V*Lq*H, Cin]
      auto mass = wgt.sum({-2, -1}).unsqueeze(-1);                                 // [V, Lq, H, 1]
      xs = l == 0 ? part : xs.add_(part);
      ones = l == 0 ? mass : ones.add_(mass);
    }
    xs = xs.view({V, Lq, H, -1});              // [V, Lq, H, Cin]
    const auto& rw = w(p, ".rayconv.weight");  // [C, Cin]
    const auto& rb = w(p, ".rayconv.bias");
    const int64_t cin = rw.size(1);
    auto wh = rw.view({H, D, cin});
    output = at::einsum("vqhc,hdc->vqhd", {xs, wh}) + ones * rb.view({H, D});
    output = output.reshape({V, Lq, H * D});
  }
  return linear(output, p, ".output_proj");
}

// lib/models/mvp_decoder.py MvPDecoderLayer.forward (batch 1, post-norm; dropout only when
// set_dropout() gave a probability, as in train mode).
at::Tensor MvPNetwork::decoder_layer(int layer, const at::Tensor& tgt_in,
                                     const at::Tensor& query_pos, const at::Tensor& reference,
                                     const std::vector<at::Tensor>& features,
                                     const std::vector<at::Tensor>& rays, const SampleRows& rows,
                                     const std::vector<ViewInput>& views,
                                     const at::Tensor& view_mask, LayerTrace* trace) const {
  const NamePrefix p = NamePrefix().add("decoder.layers.").add(layer);
  const int64_t Q = tgt_in.size(1), C = tgt_in.size(2), H = config_.nhead, hd = C / H;
  const int64_t V = static_cast<int64_t>(views.size());
  const auto fopts = tgt_in.options();

  // Self-attention (nn.MultiheadAttention, q = k = tgt + pos, v = tgt; torch 1.13 math path).
  at::Tensor tgt = tgt_in;
  const bool cpu_loops =
      !literal_ && fused_cpu_ && tgt.device().is_cpu() && tgt.scalar_type() == at::kFloat;
  if (cpu_loops && dropout_ == 0) {
    const auto& in_w = w(p, ".self_attn.in_proj_weight");
    const auto& in_b = w(p, ".self_attn.in_proj_bias");
    auto qk = dense(tgt + query_pos, in_w.slice(0, 0, 2 * C), in_b.slice(0, 0, 2 * C))
                  .reshape({Q, 2 * C})
                  .contiguous();
    auto v = dense(tgt, in_w.slice(0, 2 * C), in_b.slice(0, 2 * C)).reshape({Q, C}).contiguous();
    auto out = at::empty({1, Q, C}, fopts);
    self_attention_cpu(qk.data_ptr<float>(), v.data_ptr<float>(), Q, H, hd,
                       static_cast<float>(std::sqrt(static_cast<double>(hd))),
                       out.data_ptr<float>());
    out = linear(out, p, ".self_attn.out_proj");
    tgt = at::layer_norm(tgt + out, {C}, w(p, ".norm2.weight"), w(p, ".norm2.bias"), 1e-5);
  } else {
    const auto& in_w = w(p, ".self_attn.in_proj_weight");
    const auto& in_b = w(p, ".self_attn.in_proj_bias");
    auto qk = tgt + query_pos;
    auto q =
        at::linear(qk, in_w.slice(0, 0, C), in_b.slice(0, 0, C)).view({Q, H, hd}).transpose(0, 1);
    auto k = at::linear(qk, in_w.slice(0, C, 2 * C), in_b.slice(0, C, 2 * C))
                 .view({Q, H, hd})
                 .transpose(0, 1);
    auto v = at::linear(tgt, in_w.slice(0, 2 * C), in_b.slice(0, 2 * C))
                 .view({Q, H, hd})
                 .transpose(0, 1);
    q = q / std::sqrt(static_cast<double>(hd));
    auto attn = dropout(at::softmax(at::bmm(q, k.transpose(-2, -1)), -1));
    auto out = at::bmm(attn, v).transpose(0, 1).contiguous().view({1, Q, C});
    out = linear(out, p, ".self_attn.out_proj");
    tgt = at::layer_norm(tgt + dropout(out), {C}, w(p, ".norm2.weight"), w(p, ".norm2.bias"), 1e-5);
  }

  const int64_t F = static_cast<int64_t>(features.size());
  at::Tensor px, bounding, ref_levels;
  if (cpu_loops && reference.scalar_type() == at::kFloat) {
    c10::SmallVector<int64_t, 8> level_h, level_w;
    for (const auto& feat : features) {
      level_h.push_back(feat.size(2));
      level_w.push_back(feat.size(3));
    }
    auto ref_mm = to_mm(reference).reshape({Q, 3}).contiguous();
    px = at::empty({1, V, Q, 2}, fopts);
    bounding = at::empty({1, V, Q}, fopts.dtype(at::kBool));
    ref_levels = at::empty({V, Q, F, 2}, fopts);
    project_references_cpu(
        views, ref_mm.data_ptr<float>(), Q, static_cast<float>(config_.image_width),
        static_cast<float>(config_.image_height), level_h, level_w, px.data_ptr<float>(),
        bounding.data_ptr<bool>(), ref_levels.data_ptr<float>());
  } else {
    // Project the current 3-D estimates into every view (lib/utils/cameras.py, float32).
    // On the stack for rigs of up to 8 views (more spill to the heap).
    c10::SmallVector<float, 72> Rv;
    c10::SmallVector<float, 48> Av;
    c10::SmallVector<float, 24> Tv, kv;
    c10::SmallVector<float, 16> fv, cv, pv, whv;
    float max_wh = 0;
    for (const auto& view : views) {
      const auto& cam = view.camera;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) Rv.push_back(static_cast<float>(cam.R[r][c]));
      for (double t : cam.T) Tv.push_back(static_cast<float>(t));
      fv.insert(fv.end(), {static_cast<float>(cam.fx), static_cast<float>(cam.fy)});
      cv.insert(cv.end(), {static_cast<float>(cam.cx), static_cast<float>(cam.cy)});
      for (double k : cam.k) kv.push_back(static_cast<float>(k));
      for (double q : cam.p) pv.push_back(static_cast<float>(q));
      for (double a : view.affine) Av.push_back(static_cast<float>(a));
      whv.insert(whv.end(), {static_cast<float>(cam.width), static_cast<float>(cam.height)});
      max_wh = std::max({max_wh, static_cast<float>(cam.width), static_cast<float>(cam.height)});
    }
    auto R = at::tensor(c10::ArrayRef<float>(Rv), fopts).view({1, V, 3, 3});
    auto T = at::tensor(c10::ArrayRef<float>(Tv), fopts).view({1, V, 3, 1});
    auto f = at::tensor(c10::ArrayRef<float>(fv), fopts).view({1, V, 2, 1});
    auto c = at::tensor(c10::ArrayRef<float>(cv), fopts).view({1, V, 2, 1});
    auto kk = at::tensor(c10::ArrayRef<float>(kv), fopts).view({1, V, 3, 1});
    auto pp = at::tensor(c10::ArrayRef<float>(pv), fopts).view({1, V, 2, 1});
    auto trans = at::tensor(c10::ArrayRef<float>(Av), fopts).view({1, V, 2, 3});
    auto wh = at::tensor(c10::ArrayRef<float>(whv), fopts).view({1, V, 1, 2});

    auto ref_abs = to_mm(reference).unsqueeze(1).expand({1, V, Q, 3});  // [1, V, Q, 3]
    auto xcam = at::matmul(R, ref_abs.transpose(2, 3) - T);             // [1, V, 3, Q]
    auto y = xcam.slice(2, 0, 2) / (xcam.slice(2, 2, 3) + 1e-5);        // [1, V, 2, Q]
    auto r2 = (y * y).sum(2, true);                                     // [1, V, 1, Q]
    auto r2exp = at::cat({r2, r2 * r2, r2 * r2 * r2}, 2);               // [1, V, 3, Q]
    auto radial = 1 + (kk * r2exp).sum(2);                              // [1, V, Q]
    auto tan = pp.select(2, 0) * y.select(2, 1) + pp.select(2, 1) * y.select(2, 0);
    auto corr = (radial + 2 * tan).unsqueeze(2);
    auto ptan = at::stack({pp.select(2, 1), pp.select(2, 0)}, 2);  // [1, V, 2, 1]
    y = y * corr + at::matmul(ptan, r2);
    px = (f * y + c).transpose(2, 3);  // [1, V, Q, 2]

    bounding = (px.select(3, 0) >= 0) & (px.select(3, 1) >= 0) &
               (px.select(3, 0) < wh.select(3, 0)) & (px.select(3, 1) < wh.select(3, 1));
    auto clamped = at::clamp(px, -1.0, static_cast<double>(max_wh));
    auto homo = at::cat({clamped, at::ones({1, V, Q, 1}, fopts)}, -1);
    auto net_px = at::matmul(homo, trans.transpose(2, 3));
    const float img_wh[2] = {static_cast<float>(config_.image_width),
                             static_cast<float>(config_.image_height)};
    auto img_size = at::tensor(c10::ArrayRef<float>(img_wh), fopts);
    auto ref2d = (net_px / img_size).flatten(0, 1).unsqueeze(2);  // [V, Q, 1, 2]
    c10::SmallVector<float, 16> shape_wh, shape_wh1;
    for (const auto& feat : features) {
      shape_wh.insert(shape_wh.end(),
                      {static_cast<float>(feat.size(3)), static_cast<float>(feat.size(2))});
      shape_wh1.insert(shape_wh1.end(), {static_cast<float>(feat.size(3) - 1),
                                         static_cast<float>(feat.size(2) - 1)});
    }
    ref_levels = ref2d.expand({V, Q, F, 2}) *
                 at::tensor(c10::ArrayRef<float>(shape_wh), fopts).view({F, 2}) /
                 at::tensor(c10::ArrayRef<float>(shape_wh1), fopts).view({F, 2});
  }

  auto query = (tgt + query_pos).expand({V, Q, C});
  auto attn_out = projective_attention(layer, query, ref_levels, features, rays, rows);
  if (trace) {
    trace->ref_points_2d_px = px;
    trace->bounding = bounding;
    trace->projattn_reference_points = ref_levels;
    trace->projattn_output = attn_out;
  }
  // An absent view contributes nothing, as a view that none of the points projects into.
  if (view_mask.defined()) bounding = bounding & view_mask.view({1, V, 1});
  auto tgt2 = bounding.unsqueeze(-1) * attn_out.view({1, V, Q, C});  // [1, V, Q, C]

  const auto& fuse = config_.fuse_view_feats;
  if (fuse == "mean") {
    tgt2 = tgt2.mean(1);
  } else if (fuse == "cat_proj") {
    tgt2 = linear(tgt2.permute({0, 2, 1, 3}).contiguous().view({1, Q, V * C}), p,
                  ".fuse_view_projction");
  } else if (fuse == "sum_proj") {
    tgt2 = linear(tgt2.sum(1), p, ".fuse_view_projction");
  } else if (fuse == "attn_fuse_dot_prod" || fuse == "attn_fuse_dot_prod_proj") {
    auto weight = at::matmul(tgt2.permute({0, 2, 1, 3}), tgt.unsqueeze(-1)).softmax(-2);
    tgt2 = (tgt2.transpose(1, 2) * weight).sum(-2);
    if (fuse == "attn_fuse_dot_prod_proj") tgt2 = linear(tgt2, p, ".fuse_view_projction");
  } else {  // attn_fuse_subtract(_proj)
    auto weight = linear(at::relu(tgt2 - tgt.unsqueeze(1)), p, ".attn_proj.1");
    tgt2 = (weight * tgt2).sum(1);
    if (fuse == "attn_fuse_subtract_proj") tgt2 = linear(tgt2, p, ".fuse_view_projction");
  }
  tgt = at::layer_norm(tgt + dropout(tgt2), {C}, w(p, ".norm1.weight"), w(p, ".norm1.bias"), 1e-5);
  auto ffn = linear(dropout(activation(linear(tgt, p, ".linear1"))), p, ".linear2");
  return at::layer_norm(tgt + dropout(ffn), {C}, w(p, ".norm3.weight"), w(p, ".norm3.bias"), 1e-5);
}

// multi_view_pose_transformer.py MultiviewPosetransformer.forward after the backbone, with
// MvPDecoder's refinement loop and the per-layer heads.
NetworkOutput MvPNetwork::decode(std::vector<at::Tensor> features,
                                 const std::vector<ViewInput>& views, std::vector<at::Tensor> rays,
                                 bool trace, const std::vector<bool>& present) const {
  TORCH_CHECK(static_cast<int>(views.size()) == config_.num_views, "expected ", config_.num_views,
              " views, got ", views.size());
  NetworkOutput out;
  // One allocation per list instead of one per doubling.
  const auto layers = static_cast<std::size_t>(std::max(0, config_.num_decoder_layers));
  for (auto* list : {&out.hs, &out.references, &out.logits, &out.poses, &out.joint_logits})
    list->reserve(layers);
  const int64_t C = config_.d_model, N = config_.num_instance, J = config_.num_keypoints;
  if (rays.empty()) rays = camera_embeddings(features, views);

  // Absent views (lost cameras): zero features (what the query adaptation pools and the
  // projective attention samples) and a mask that keeps them out of the view fusion.
  at::Tensor view_mask;
  if (!present.empty()) {
    TORCH_CHECK(present.size() == views.size(), "expected ", views.size(), " presence flags, got ",
                present.size());
    if (std::find(present.begin(), present.end(), false) != present.end()) {
      std::vector<std::uint8_t> flags(present.begin(), present.end());
      view_mask = at::tensor(c10::ArrayRef<std::uint8_t>(flags), at::kByte).to(device_, at::kBool);
      for (auto& f : features)
        f = f * view_mask.to(f.scalar_type()).view({static_cast<int64_t>(views.size()), 1, 1, 1});
    }
  }

  at::Tensor embeds;
  if (config_.query_embed_type == "per_joint") {
    embeds = w("query_embed.weight");
  } else {
    embeds =
        (w("joint_embedding.weight").unsqueeze(0) + w("instance_embedding.weight").unsqueeze(1))
            .flatten(0, 1);
    if (config_.query_embed_type == "image_person_joint")
      embeds = embeds + w("image_embedding.weight");
  }
  auto query_pos = embeds.slice(1, 0, C).unsqueeze(0);
  auto tgt = embeds.slice(1, C).unsqueeze(0);

  at::Tensor reference;
  if (config_.query_adaptation) {
    c10::SmallVector<at::Tensor, 4> pooled;
    for (int l = 0; l < 3; ++l) pooled.push_back(at::adaptive_avg_pool2d(features[l], {1, 1}));
    auto feats = at::cat(pooled, 1).squeeze().view({1, -1});
    auto ref_feats = linear(feats, "reference_feats").unsqueeze(0);
    reference = at::sigmoid(linear(query_pos + ref_feats, "reference_points"));
  } else {
    reference = at::sigmoid(linear(query_pos, "reference_points"));
  }
  out.reference_points_init = reference;

  // Pixel-major rows of every view, one tensor per level, shared by the layers' ProjAttn.
  SampleRows rows;
  if (!literal_) {
    const int64_t R = rays.empty() ? 0 : rays[0].size(-1);
    rows.fused = fused_cpu_ && device_.is_cpu() && tgt.scalar_type() == at::kFloat &&
                 rayconv_by_head_.size() == layers;
    for (const auto& wt : rayconv_by_head_)
      rows.fused = rows.fused && wt.size(1) == C + R && wt.size(2) == C / config_.nhead;
    for (std::size_t l = 0; l < features.size(); ++l) {
      auto f = features[l].permute({0, 2, 3, 1});  // [V, h, w, C]
      if (rows.fused) {
        // A view of the channels-last backbone output (no copy); rays as rows of their own.
        rows.features.push_back(f.reshape({-1, f.size(3)}).to(at::kFloat).contiguous());
        if (R > 0) rows.rays.push_back(rays[l].reshape({-1, R}).to(at::kFloat).contiguous());
      } else {
        auto joined = R > 0 ? at::cat({f, rays[l]}, -1) : f;
        rows.features.push_back(joined.reshape({-1, joined.size(3)}).contiguous());
      }
    }
  }

  at::Tensor output = tgt;
  for (int l = 0; l < config_.num_decoder_layers; ++l) {
    LayerTrace lt;
    output = decoder_layer(l, output, query_pos, detach_refs_ ? reference.detach() : reference,
                           features, rays, rows, views, view_mask, trace ? &lt : nullptr);
    const NamePrefix pose_embed = NamePrefix().add("pose_embed.").add(l);
    const NamePrefix class_embed = NamePrefix().add("class_embed.").add(l);
    auto coord = at::sigmoid(mlp(output, pose_embed) + inverse_sigmoid(reference));
    if (config_.with_pose_refine) reference = detach_refs_ ? coord.detach() : coord;
    out.hs.push_back(output);
    out.references.push_back(reference);

    auto joint_logits = linear(output, class_embed).view({1, N, J, 2});
    at::Tensor logits;
    if (config_.pred_class_fuse == "mean") {
      logits = inverse_sigmoid(joint_logits.sigmoid().mean(2));
    } else if (config_.pred_class_fuse == "feat_mean_pool") {
      logits = joint_logits.mean(2);
    } else {
      logits = linear(std::get<0>(output.view({1, N, J, C}).max(2)), class_embed);
    }
    if (config_.convert_joint_format_indices) {
      const auto& idx = *config_.convert_joint_format_indices;
      auto index = at::tensor(std::vector<int64_t>(idx.begin(), idx.end()), at::kLong).to(device_);
      coord = coord.view({1, N, J, 3}).index_select(2, index).flatten(1, 2);
      joint_logits = joint_logits.index_select(2, index);
    }
    out.logits.push_back(logits);
    out.poses.push_back(coord);
    out.joint_logits.push_back(joint_logits);
    if (trace) out.trace.push_back(std::move(lt));
  }
  out.features = std::move(features);
  out.rays = std::move(rays);
  return out;
}

}  // namespace mvpd::inference
