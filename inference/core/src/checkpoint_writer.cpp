// torch.save-compatible writer. data.pkl is pickle protocol 2 exactly as torch.save lays out a
// state dict: OrderedDict(key -> torch._utils._rebuild_tensor_v2(persistent storage id, offset,
// size, stride, requires_grad=False, OrderedDict())), storages in data/<n>.
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/base/atomic_file.hpp"
#include "mvpd/inference/core/torch_error.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <ATen/core/Generator.h>
#include <c10/util/Exception.h>
#include <caffe2/serialize/inline_container.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

namespace mvpd::inference {
namespace {

class PickleWriter {
 public:
  void proto() { out_ += "\x80\x02"; }
  void stop() { out_ += '.'; }
  void mark() { out_ += '('; }
  void tuple() { out_ += 't'; }
  void empty_tuple() { out_ += ')'; }
  void reduce() { out_ += 'R'; }
  void setitems() { out_ += 'u'; }
  void binpersid() { out_ += 'Q'; }
  void new_false() { out_ += '\x89'; }
  void global(const std::string& module, const std::string& name) {
    out_ += 'c';
    out_ += module;
    out_ += '\n';
    out_ += name;
    out_ += '\n';
  }
  void unicode(const std::string& s) {
    out_ += 'X';
    const auto n = static_cast<std::uint32_t>(s.size());
    for (int i = 0; i < 4; ++i) out_ += static_cast<char>((n >> (8 * i)) & 0xff);
    out_ += s;
  }
  void integer(std::int64_t v) {
    if (v >= 0 && v < 256) {
      out_ += 'K';
      out_ += static_cast<char>(v);
    } else if (v >= 0 && v < 65536) {
      out_ += 'M';
      out_ += static_cast<char>(v & 0xff);
      out_ += static_cast<char>((v >> 8) & 0xff);
    } else if (v >= INT32_MIN && v <= INT32_MAX) {
      out_ += 'J';
      const auto u = static_cast<std::uint32_t>(static_cast<std::int32_t>(v));
      for (int i = 0; i < 4; ++i) out_ += static_cast<char>((u >> (8 * i)) & 0xff);
    } else {
      // LONG1: little-endian two's complement, 8 bytes.
      out_ += '\x8a';
      out_ += static_cast<char>(8);
      const auto u = static_cast<std::uint64_t>(v);
      for (int i = 0; i < 8; ++i) out_ += static_cast<char>((u >> (8 * i)) & 0xff);
    }
  }
  void int_tuple(const c10::IntArrayRef values) {
    mark();
    for (auto v : values) integer(v);
    tuple();
  }
  void ordered_dict() {
    global("collections", "OrderedDict");
    empty_tuple();
    reduce();
  }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

const char* storage_name(c10::ScalarType t) {
  switch (t) {
    case at::kFloat:
      return "FloatStorage";
    case at::kHalf:
      return "HalfStorage";
    case at::kDouble:
      return "DoubleStorage";
    case at::kBFloat16:
      return "BFloat16Storage";
    case at::kLong:
      return "LongStorage";
    case at::kInt:
      return "IntStorage";
    case at::kShort:
      return "ShortStorage";
    case at::kChar:
      return "CharStorage";
    case at::kByte:
      return "ByteStorage";
    case at::kBool:
      return "BoolStorage";
    default:
      return nullptr;
  }
}

}  // namespace

Status write_tensor_file(const std::string& path, const TensorDict& dict) {
  // Every LibTorch failure while writing is reported as kIo ("cannot write the checkpoint"), as
  // before the classifier existed, except running out of memory (kResourceExhausted).
  const std::string context = path + ": cannot write the checkpoint";
  return torch_guard(context, TorchOrigin::kFileIo, [&]() -> Status {
    PickleWriter p;
    p.proto();
    p.ordered_dict();
    p.mark();
    // One record per distinct storage; aliases (decoder.pose_embed.* = pose_embed.*) reuse it.
    std::unordered_map<const void*, std::pair<std::string, at::Tensor>> storages;
    std::vector<std::pair<std::string, at::Tensor>> records;
    for (const auto& [name, original] : dict.entries) {
      const char* type = storage_name(original.scalar_type());
      if (type == nullptr) {
        return make_error(ErrorCode::kInvalidInput,
                          path + ": tensor '" + name + "' has a dtype torch.save cannot name");
      }
      const void* key = original.storage().data();
      auto it = storages.find(key);
      if (it == storages.end()) {
        // The whole storage is written, so views keep their offset and strides.
        at::Tensor flat =
            at::empty({static_cast<long>(original.storage().nbytes() / original.element_size())},
                      original.options());
        flat.set_(original.storage(), 0, {flat.numel()}, {1});
        at::Tensor cpu = flat.to(at::kCPU).contiguous().clone();
        const std::string record = std::to_string(records.size());
        it = storages.emplace(key, std::make_pair(record, cpu)).first;
        records.emplace_back(record, cpu);
      }
      p.unicode(name);
      p.global("torch._utils", "_rebuild_tensor_v2");
      p.mark();
      {
        p.mark();
        p.unicode("storage");
        p.global("torch", type);
        p.unicode(it->second.first);
        p.unicode("cpu");
        p.integer(it->second.second.numel());
        p.tuple();
        p.binpersid();
      }
      p.integer(original.storage_offset());
      p.int_tuple(original.sizes());
      p.int_tuple(original.strides());
      p.new_false();
      p.ordered_dict();
      p.tuple();
      p.reduce();
    }
    p.setitems();
    p.stop();

    // Readers (a daemon reloading, a resumed training run) never see half a checkpoint.
    return replace_file_atomically(path, [&](const std::string& tmp) -> Status {
      // The guard is repeated inside: an exception must not cross replace_file_atomically,
      // which removes the temporary only when the writer returns an error.
      return torch_guard(context, TorchOrigin::kFileIo, [&]() -> Status {
        caffe2::serialize::PyTorchStreamWriter writer(tmp);
        writer.writeRecord("data.pkl", p.bytes().data(), p.bytes().size());
        for (const auto& [record, tensor] : records) {
          writer.writeRecord("data/" + record, tensor.data_ptr(),
                             static_cast<std::size_t>(tensor.numel()) * tensor.element_size());
        }
        writer.writeEndOfFile();
        return {};
      });
    });
  });
}

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// "<prefix>.<k>.<rest>" -> ("<prefix>.", k, "<rest>") when `name` starts with `prefix` followed by
// an index; used to find the module a cloned tensor copies.
bool split_index(const std::string& name, const std::string& prefix, int& index,
                 std::string& rest) {
  if (!starts_with(name, prefix)) return false;
  std::size_t pos = prefix.size();
  std::size_t dot = name.find('.', pos);
  if (dot == std::string::npos || dot == pos) return false;
  for (std::size_t i = pos; i < dot; ++i)
    if (name[i] < '0' || name[i] > '9') return false;
  index = std::stoi(name.substr(pos, dot - pos));
  rest = name.substr(dot + 1);
  return true;
}

// nn.init.xavier_uniform_ on a 2-D weight [out, in].
at::Tensor xavier(const std::vector<int64_t>& shape, at::Generator& gen) {
  const double bound = std::sqrt(6.0 / static_cast<double>(shape[0] + shape[1]));
  return at::empty(shape).uniform_(-bound, bound, gen);
}

// nn.Linear's own reset_parameters: kaiming_uniform_(a=sqrt(5)) for the weight and
// U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for the bias; both bounds come to 1/sqrt(fan_in).
at::Tensor linear_default(const std::vector<int64_t>& shape, int64_t fan_in, at::Generator& gen) {
  const double bound = fan_in > 0 ? 1.0 / std::sqrt(static_cast<double>(fan_in)) : 0.0;
  return at::empty(shape).uniform_(-bound, bound, gen);
}

// ProjAttn._reset_parameters: the sampling offsets of head h point in direction 2*pi*h/H
// (scaled to the unit square's border), point p at distance p + 1; the same float32 operations
// in the same order, so the values equal the authors' bit for bit.
at::Tensor sampling_offset_grid(int64_t heads, int64_t levels, int64_t points) {
  auto thetas = at::arange(heads, at::kFloat).mul(2.0 * M_PI / static_cast<double>(heads));
  auto grid = at::stack({thetas.cos(), thetas.sin()}, -1);
  grid = grid.div(std::get<0>(grid.abs().max(-1, true)))
             .view({heads, 1, 1, 2})
             .repeat({1, levels, points, 1});
  for (int64_t i = 0; i < points; ++i) grid.select(2, i).mul_(static_cast<double>(i + 1));
  return grid.reshape({-1}).contiguous();
}

// One freshly initialised tensor the way the authors' constructors leave it (before any copy:
// the caller clones decoder layers and per-layer heads).
at::Tensor initial_tensor(const ModelConfig& config, const ParameterSpec& spec,
                          const std::map<std::string, std::vector<int64_t>>& shapes,
                          at::Generator& gen) {
  const std::string& n = spec.name;
  std::vector<int64_t> shape(spec.shape.begin(), spec.shape.end());
  if (spec.integer) return at::zeros(shape, at::kLong);
  auto fan_in_of_weight = [&](const std::string& bias_name) -> int64_t {
    const std::string weight = bias_name.substr(0, bias_name.size() - 4) + "weight";
    auto it = shapes.find(weight);
    if (it == shapes.end() || it->second.size() < 2) return 0;
    int64_t fan_in = it->second[1];
    for (std::size_t i = 2; i < it->second.size(); ++i) fan_in *= it->second[i];
    return fan_in;
  };

  // PoseResNet.init_weights without a pretrained file: every convolution N(0, 0.001), every
  // BatchNorm weight 1 and bias 0, fresh running statistics; the deconvolutions' biases 0, the
  // one biased Conv2d (final_layer) keeps nn.Conv2d's own U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
  if (starts_with(n, "backbone.")) {
    if (starts_with(n, "backbone.final_layer.") && ends_with(n, ".bias"))
      return linear_default(shape, fan_in_of_weight(n), gen);
    if (ends_with(n, "running_var")) return at::ones(shape);
    if (ends_with(n, "running_mean") || ends_with(n, ".bias")) return at::zeros(shape);
    if (shape.size() >= 2) return at::normal(0.0, 0.001, shape, gen);
    return at::ones(shape);  // BatchNorm weight
  }
  // nn.Embedding and the nn.Parameters the authors normal_() (view_embed). level_embed is an
  // uninitialised torch.Tensor in their code that the forward pass never reads: N(0, 1) too.
  if (n == "view_embed" || n == "level_embed" || ends_with(n, "embedding.weight") ||
      n == "query_embed.weight")
    return at::normal(0.0, 1.0, shape, gen);
  if (n == "criterion.empty_weight") {
    auto t = at::ones(shape);
    t[t.size(0) - 1].fill_(0.1);  // SetCriterion.eos_coef
    return t;
  }
  if (n == "reference_points.weight") return xavier(shape, gen);
  if (n == "reference_points.bias") return at::zeros(shape);
  if (n.find(".proj_attn.") != std::string::npos) {
    if (ends_with(n, "sampling_offsets.bias")) {
      return sampling_offset_grid(config.nhead, config.num_feature_levels, config.dec_n_points);
    }
    if (ends_with(n, "rayconv.weight") || ends_with(n, "output_proj.weight"))
      return xavier(shape, gen);
    return at::zeros(shape);  // sampling_offsets.weight, attention_weights.*, the biases
  }
  if (n.find(".norm") != std::string::npos)
    return ends_with(n, ".weight") ? at::ones(shape) : at::zeros(shape);  // nn.LayerNorm
  // nn.MultiheadAttention._reset_parameters: xavier in-projection, zero biases; its out_proj
  // keeps nn.Linear's own weight initialisation.
  if (ends_with(n, "self_attn.in_proj_weight")) return xavier(shape, gen);
  if (ends_with(n, "self_attn.in_proj_bias") || ends_with(n, "self_attn.out_proj.bias"))
    return at::zeros(shape);
  if (starts_with(n, "class_embed.") && ends_with(n, ".bias")) {
    // Focal-loss prior: every query starts as "no person" with p = 0.01.
    return at::full(shape, -std::log((1 - 0.01) / 0.01));
  }
  if (starts_with(n, "pose_embed.") || starts_with(n, "decoder.pose_embed.")) {
    // The pose head's last layer starts at zero: the first offsets leave the reference points
    // where they are. Without per-layer refinement the authors also start z's logit at -2.
    const std::string last = ".layers." + std::to_string(config.pose_embed_layer - 1) + ".";
    if (n.find(last) != std::string::npos) {
      auto t = at::zeros(shape);
      if (!config.with_pose_refine && ends_with(n, ".bias") && t.size(0) > 2)
        t.slice(0, 2).fill_(-2.0);
      return t;
    }
  }
  // Every other linear: nn.Linear's own initialisation.
  if (shape.size() == 2) return linear_default(shape, shape[1], gen);
  if (shape.size() == 1 && ends_with(n, ".bias"))
    return linear_default(shape, fan_in_of_weight(n), gen);
  return at::normal(0.0, 0.02, shape, gen);  // no official tensor reaches this
}

}  // namespace

Result<TensorDict> initialized_state_dict(const ModelConfig& config, std::uint64_t seed,
                                          bool half) {
  MVPD_TRY(config.validate());
  return torch_guard("cannot initialise the model", [&]() -> Result<TensorDict> {
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
    const auto layout = official_state_dict_layout(config);
    std::map<std::string, std::vector<int64_t>> shapes;
    for (const auto& spec : layout) shapes[spec.name] = {spec.shape.begin(), spec.shape.end()};

    // The authors build one decoder layer and deep-copy it (_get_clones), and likewise the
    // per-layer class and pose heads (with_pose_refine) or repeat the same module (without);
    // decoder.pose_embed is the same modules as pose_embed.
    std::map<std::string, at::Tensor> by_name;
    TensorDict dict;
    for (const auto& spec : layout) {
      std::string name = spec.name;
      bool alias = false;
      if (starts_with(name, "decoder.pose_embed.")) {
        name = name.substr(std::string("decoder.").size());
        alias = true;
      }
      int index = 0;
      std::string rest;
      std::string source;
      bool share = false;
      if (split_index(name, "decoder.layers.", index, rest) && index > 0) {
        source = "decoder.layers.0." + rest;
      } else if ((split_index(name, "pose_embed.", index, rest) ||
                  split_index(name, "class_embed.", index, rest)) &&
                 index > 0) {
        source = name.substr(0, name.find('.') + 1) + "0." + rest;
        share = !config.with_pose_refine;
      }
      at::Tensor t;
      if (auto it = by_name.find(name); it != by_name.end()) {
        t = it->second;
      } else if (!source.empty() && by_name.count(source)) {
        t = share ? by_name[source] : by_name[source].clone();
      } else {
        ParameterSpec canonical = spec;
        canonical.name = name;
        t = initial_tensor(config, canonical, shapes, gen);
        if (half && !spec.integer) t = t.to(at::kHalf);
      }
      if (!alias || !by_name.count(name)) by_name[name] = t;
      dict.entries.emplace_back(spec.name, t);
    }
    return dict;
  });
}

}  // namespace mvpd::inference
