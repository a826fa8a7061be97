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

Result<TensorDict> initialized_state_dict(const ModelConfig& config, std::uint64_t seed,
                                          bool half) {
  MVPD_TRY(config.validate());
  return torch_guard("cannot initialise the model", [&]() -> Result<TensorDict> {
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
    TensorDict dict;
    std::map<std::string, at::Tensor> by_name;
    const auto layout = official_state_dict_layout(config);
    auto ends_with = [](const std::string& s, const std::string& suffix) {
      return s.size() >= suffix.size() &&
             s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    for (const auto& spec : layout) {
      // The official model registers decoder.pose_embed as the same modules as pose_embed.
      const std::string alias_prefix = "decoder.pose_embed.";
      if (spec.name.rfind(alias_prefix, 0) == 0) {
        auto it = by_name.find(spec.name.substr(std::string("decoder.").size()));
        if (it != by_name.end()) {
          dict.entries.emplace_back(spec.name, it->second);
          continue;
        }
      }
      std::vector<int64_t> shape(spec.shape.begin(), spec.shape.end());
      at::Tensor t;
      if (spec.integer) {
        t = at::zeros(shape, at::kLong);
      } else if (ends_with(spec.name, "running_var")) {
        t = at::ones(shape);
      } else if (ends_with(spec.name, "running_mean") || ends_with(spec.name, ".bias")) {
        t = at::zeros(shape);
        if (spec.name.rfind("class_embed.", 0) == 0) {
          // Focal-loss prior: every query starts as "no person" with p = 0.01.
          t.fill_(-std::log((1 - 0.01) / 0.01));
        }
      } else if (spec.name.find(".bn") != std::string::npos ||
                 spec.name.find("downsample.1.") != std::string::npos ||
                 spec.name.find("norm") != std::string::npos ||
                 (spec.name.rfind("backbone.deconv_layers.", 0) == 0 && shape.size() == 1)) {
        t = at::ones(shape);  // BatchNorm / LayerNorm weight
      } else if (shape.size() >= 2 && spec.name.rfind("backbone.", 0) == 0) {
        t = at::normal(0.0, 0.001, shape, gen);
      } else if (shape.size() == 2 && spec.name.find("embed") != std::string::npos &&
                 !ends_with(spec.name, "layers.0.weight") &&
                 spec.name.find("layers.") == std::string::npos) {
        t = at::normal(0.0, 1.0, shape, gen);  // nn.Embedding
      } else if (shape.size() >= 2) {
        const double fan_in = static_cast<double>(shape[1]);
        const double fan_out = static_cast<double>(shape[0]);
        const double bound = std::sqrt(6.0 / (fan_in + fan_out));
        t = at::empty(shape).uniform_(-bound, bound, gen);
      } else {
        t = at::normal(0.0, 0.02, shape, gen);
      }
      if (half && !spec.integer) t = t.to(at::kHalf);
      by_name[spec.name] = t;
      dict.entries.emplace_back(spec.name, t);
    }
    return dict;
  });
}

}  // namespace mvpd::inference
