// torch.save zip reader: PyTorchStreamReader for the archive, a small pickle interpreter for
// data.pkl. Only the opcodes and globals torch.save emits for dicts of tensors are understood;
// anything else becomes an opaque object (harmless inside e.g. an optimizer entry) or an error.
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/torch_error.hpp"

#include <unistd.h>

#include <ATen/Functions.h>
#include <c10/util/Exception.h>
#include <caffe2/serialize/inline_container.h>

#include "mvpd/base/input_file.hpp"
#include "mvpd/inference/model/checkpoint_index.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>

#ifdef MVPD_HAVE_LIBZIP
#include <zip.h>
#endif

namespace mvpd::inference {
namespace {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

struct Value {
  enum class Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kString,
    kTuple,
    kList,
    kDict,
    kTensor,
    kGlobal,
    kStorage,
    kObject,
    kMark
  };
  Kind kind = Kind::kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;  // string / bytes / global "module.name"
  std::vector<ValuePtr> items;
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;
  at::Tensor tensor;  // kTensor, kStorage (flat)
};

struct PickleError {
  std::string message;
};

c10::ScalarType storage_dtype(const std::string& global) {
  static const std::map<std::string, c10::ScalarType> kTypes = {
      {"torch.FloatStorage", at::kFloat},   {"torch.HalfStorage", at::kHalf},
      {"torch.DoubleStorage", at::kDouble}, {"torch.BFloat16Storage", at::kBFloat16},
      {"torch.LongStorage", at::kLong},     {"torch.IntStorage", at::kInt},
      {"torch.ShortStorage", at::kShort},   {"torch.CharStorage", at::kChar},
      {"torch.ByteStorage", at::kByte},     {"torch.BoolStorage", at::kBool}};
  auto it = kTypes.find(global);
  if (it == kTypes.end()) throw PickleError{"unsupported storage type " + global};
  return it->second;
}

std::vector<int64_t> int_list(const ValuePtr& v, const char* what) {
  if (!v || (v->kind != Value::Kind::kTuple && v->kind != Value::Kind::kList))
    throw PickleError{std::string("tensor ") + what + " is not a tuple"};
  std::vector<int64_t> out;
  for (const auto& e : v->items) {
    if (e->kind != Value::Kind::kInt)
      throw PickleError{std::string("tensor ") + what + " entry is not an integer"};
    out.push_back(e->i);
  }
  return out;
}

// Values a data.pkl may create (a state dict's: a few per tensor); bounds what a hostile file
// can make this allocate. The same bound as the torch-free index (inference/model).
constexpr std::size_t kMaxPickleValues = std::size_t{1} << 20;

class Unpickler {
 public:
  Unpickler(const std::string& data, caffe2::serialize::PyTorchStreamReader& reader)
      : data_(data), reader_(reader) {}
  Unpickler(const Unpickler&) = delete;
  Unpickler& operator=(const Unpickler&) = delete;
  // Every value made is held in values_ until here, where the containers are emptied first: a
  // hostile pickle can nest lists a million deep (recursive shared_ptr destruction would overflow
  // the stack) or append a list to itself (a cycle shared_ptr never frees).
  ~Unpickler() {
    for (const ValuePtr& v : values_) {
      v->items.clear();
      v->dict.clear();
    }
  }

  ValuePtr make(Value::Kind kind) {
    if (values_.size() >= kMaxPickleValues) throw PickleError{"data.pkl holds too many objects"};
    auto v = std::make_shared<Value>();
    v->kind = kind;
    values_.push_back(v);
    return v;
  }

  ValuePtr run() {
    while (true) {
      if (pos_ >= data_.size()) throw PickleError{"data.pkl ends without STOP"};
      const std::size_t at = pos_;
      const auto op = static_cast<uint8_t>(data_[pos_++]);
      switch (op) {
        case 0x80:
          read(1);
          break;  // PROTO
        case 0x95:
          read(8);
          break;  // FRAME
        case '}':
          push(make(Value::Kind::kDict));
          break;
        case ']':
          push(make(Value::Kind::kList));
          break;
        case ')':
          push(make(Value::Kind::kTuple));
          break;
        case '(':
          push(make(Value::Kind::kMark));
          break;
        case 'q':
          memo_[u8()] = top();
          break;
        case 'r':
          memo_[u32()] = top();
          break;
        case 0x94:
          memo_[memo_.size()] = top();
          break;  // MEMOIZE
        case 'h':
          push(memo(u8()));
          break;
        case 'j':
          push(memo(u32()));
          break;
        case 'c': {
          std::string module = line();
          std::string name = line();
          auto g = make(Value::Kind::kGlobal);
          g->s = module + "." + name;
          push(g);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          auto name = pop();
          auto module = pop();
          auto g = make(Value::Kind::kGlobal);
          g->s = module->s + "." + name->s;
          push(g);
          break;
        }
        case 'X':
          push_string(u32());
          break;
        case 0x8c:
          push_string(u8());
          break;
        case 0x8d:
          push_string(static_cast<std::size_t>(u64()));
          break;
        case 'T':
          push_string(u32());
          break;
        case 'U':
          push_string(u8());
          break;
        case 'B':
          push_string(u32());
          break;
        case 'C':
          push_string(u8());
          break;
        case 'K':
          push_int(u8());
          break;
        case 'M':
          push_int(u16());
          break;
        case 'J':
          push_int(static_cast<int32_t>(u32()));
          break;
        case 0x8a: {  // LONG1
          const std::size_t n = u8();
          const std::string bytes = read(n);
          if (n > 8) throw PickleError{"integer wider than 64 bits"};
          int64_t v = 0;
          for (std::size_t k = 0; k < n; ++k)
            v |= static_cast<int64_t>(static_cast<uint8_t>(bytes[k])) << (8 * k);
          if (n > 0 && n < 8 && (static_cast<uint8_t>(bytes[n - 1]) & 0x80))
            v -= int64_t{1} << (8 * n);
          push_int(v);
          break;
        }
        case 'G': {
          const std::string b = read(8);
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<uint8_t>(b[k]);
          double d;
          std::memcpy(&d, &bits, 8);
          auto v = make(Value::Kind::kFloat);
          v->f = d;
          push(v);
          break;
        }
        case 'N':
          push(make(Value::Kind::kNone));
          break;
        case 0x88:
        case 0x89: {
          auto v = make(Value::Kind::kBool);
          v->i = op == 0x88;
          push(v);
          break;
        }
        case 't': {
          auto items = pop_to_mark();
          auto v = make(Value::Kind::kTuple);
          v->items = std::move(items);
          push(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {
          const int n = op - 0x84;
          auto v = make(Value::Kind::kTuple);
          v->items.resize(n);
          for (int k = n - 1; k >= 0; --k) v->items[k] = pop();
          push(v);
          break;
        }
        case 'R': {
          auto args = pop();
          auto fn = pop();
          push(reduce(fn, args));
          break;
        }
        case 0x81: {  // NEWOBJ
          pop();
          pop();
          push(make(Value::Kind::kObject));
          break;
        }
        case 'b':
          pop();
          break;  // BUILD: state ignored (OrderedDict _metadata, object state)
        case 's': {
          auto value = pop();
          auto key = pop();
          set_item(top(), key, value);
          break;
        }
        case 'u': {
          auto items = pop_to_mark();
          if (items.size() % 2) throw PickleError{"SETITEMS with an odd number of items"};
          auto d = top();
          for (std::size_t k = 0; k < items.size(); k += 2) set_item(d, items[k], items[k + 1]);
          break;
        }
        case 'a': {
          auto value = pop();
          append(top(), value);
          break;
        }
        case 'e': {
          auto items = pop_to_mark();
          auto l = top();
          for (auto& item : items) append(l, item);
          break;
        }
        case 'Q':
          push(persistent_load(pop()));
          break;
        case '0':
          pop();
          break;
        case '1':
          pop_to_mark();
          break;
        case '2':
          push(top());
          break;
        case '.':
          return pop();
        default: {
          std::ostringstream msg;
          msg << "unsupported pickle opcode 0x" << std::hex << static_cast<int>(op) << std::dec
              << " at byte " << at << " of data.pkl";
          throw PickleError{msg.str()};
        }
      }
    }
  }

 private:
  std::string read(std::size_t n) {
    if (pos_ + n > data_.size()) throw PickleError{"data.pkl is truncated"};
    std::string out = data_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  uint64_t le(std::size_t n) {
    const std::string b = read(n);
    uint64_t v = 0;
    for (std::size_t k = 0; k < n; ++k)
      v |= static_cast<uint64_t>(static_cast<uint8_t>(b[k])) << (8 * k);
    return v;
  }
  std::size_t u8() { return static_cast<std::size_t>(le(1)); }
  std::size_t u16() { return static_cast<std::size_t>(le(2)); }
  uint32_t u32() { return static_cast<uint32_t>(le(4)); }
  uint64_t u64() { return le(8); }
  std::string line() {
    const auto end = data_.find('\n', pos_);
    if (end == std::string::npos) throw PickleError{"data.pkl is truncated"};
    std::string out = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  void push_int(int64_t i) {
    auto v = make(Value::Kind::kInt);
    v->i = i;
    push(v);
  }
  void push_string(std::size_t n) {
    auto v = make(Value::Kind::kString);
    v->s = read(n);
    push(v);
  }
  ValuePtr pop() {
    if (stack_.empty() || stack_.back()->kind == Value::Kind::kMark)
      throw PickleError{"pickle stack underflow"};
    auto v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr top() {
    if (stack_.empty()) throw PickleError{"pickle stack underflow"};
    return stack_.back();
  }
  ValuePtr memo(std::size_t k) {
    auto it = memo_.find(k);
    if (it == memo_.end()) throw PickleError{"pickle memo entry " + std::to_string(k) + " missing"};
    return it->second;
  }
  std::vector<ValuePtr> pop_to_mark() {
    std::vector<ValuePtr> items;
    while (true) {
      if (stack_.empty()) throw PickleError{"pickle MARK missing"};
      auto v = stack_.back();
      stack_.pop_back();
      if (v->kind == Value::Kind::kMark) break;
      items.push_back(v);
    }
    return {items.rbegin(), items.rend()};
  }
  static void set_item(const ValuePtr& d, ValuePtr key, ValuePtr value) {
    if (d->kind == Value::Kind::kDict) d->dict.emplace_back(std::move(key), std::move(value));
    // SETITEM on an opaque object: ignore.
  }
  static void append(const ValuePtr& l, ValuePtr value) {
    if (l->kind == Value::Kind::kList) l->items.push_back(std::move(value));
  }

  ValuePtr reduce(const ValuePtr& fn, const ValuePtr& args) {
    if (fn->kind != Value::Kind::kGlobal) return make(Value::Kind::kObject);
    const std::string& name = fn->s;
    if (name == "collections.OrderedDict") return make(Value::Kind::kDict);
    // torch::pickle_save (TorchScript pickler) tags typed containers: restore_type_tag(obj, type).
    if (name == "torch.jit._pickle.restore_type_tag" && !args->items.empty()) return args->items[0];
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      if (args->items.size() < 4) throw PickleError{"_rebuild_tensor_v2 with too few arguments"};
      const auto& storage = args->items[0];
      if (storage->kind != Value::Kind::kStorage) throw PickleError{"tensor without a storage"};
      if (args->items[1]->kind != Value::Kind::kInt)
        throw PickleError{"tensor storage offset is not an integer"};
      const int64_t offset = args->items[1]->i;
      const auto size = int_list(args->items[2], "size");
      const auto stride = int_list(args->items[3], "stride");
      int64_t extent = offset + 1;
      for (std::size_t k = 0; k < size.size(); ++k) {
        if (size[k] == 0) extent = 0;
        if (extent > 0) extent += (size[k] - 1) * stride[k];
      }
      if (extent > storage->tensor.numel())
        throw PickleError{"tensor extends past the end of its storage"};
      auto v = make(Value::Kind::kTensor);
      v->tensor = storage->tensor.as_strided(size, stride, offset);
      return v;
    }
    if (name == "torch._utils._rebuild_parameter" ||
        name == "torch._utils._rebuild_parameter_with_state") {
      if (args->items.empty() || args->items[0]->kind != Value::Kind::kTensor)
        throw PickleError{"_rebuild_parameter without a tensor"};
      return args->items[0];
    }
    if (name.rfind("torch._utils._rebuild", 0) == 0)
      throw PickleError{"unsupported tensor kind " + name + " (quantized/sparse/meta tensors)"};
    return make(Value::Kind::kObject);
  }

  ValuePtr persistent_load(const ValuePtr& pid) {
    if (pid->kind != Value::Kind::kTuple || pid->items.size() < 5 ||
        pid->items[0]->kind != Value::Kind::kString || pid->items[0]->s != "storage")
      throw PickleError{"unsupported persistent id (expected a storage)"};
    const auto dtype = storage_dtype(pid->items[1]->s);
    const std::string key = pid->items[2]->s;
    const int64_t numel = pid->items[4]->i;
    auto cached = storages_.find(key);
    if (cached != storages_.end()) return cached->second;
    const std::string record = "data/" + key;
    if (!reader_.hasRecord(record)) throw PickleError{"storage record " + record + " is missing"};
    at::DataPtr ptr;
    std::size_t bytes = 0;
    std::tie(ptr, bytes) = reader_.getRecord(record);
    auto flat = at::empty({numel}, at::TensorOptions().dtype(dtype));
    const std::size_t need = static_cast<std::size_t>(numel) * flat.element_size();
    if (bytes < need)
      throw PickleError{"storage record " + record + " holds " + std::to_string(bytes) +
                        " bytes, expected " + std::to_string(need)};
    if (need) std::memcpy(flat.data_ptr(), ptr.get(), need);
    auto v = make(Value::Kind::kStorage);
    v->tensor = flat;
    storages_[key] = v;
    return v;
  }

  const std::string& data_;
  caffe2::serialize::PyTorchStreamReader& reader_;
  std::size_t pos_ = 0;
  std::vector<ValuePtr> stack_;
  std::unordered_map<std::size_t, ValuePtr> memo_;
  std::unordered_map<std::string, ValuePtr> storages_;
  std::vector<ValuePtr> values_;
};

Error file_error(const std::string& path, const std::string& problem,
                 ErrorCode code = ErrorCode::kInvalidInput) {
  return make_error(code, "checkpoint " + path + ": " + problem);
}

#if defined(MVPD_HAVE_LIBZIP) && !defined(MVPD_HAVE_CHECKPOINT_INDEX)
std::string zip_message(zip_error_t* error) {
  return zip_error_strerror(error);
}

// Reads every member of the archive through libzip, which checks each member's CRC-32 against
// the central directory when the last byte is read (ZIP_ER_CRC), and checks that local and
// central headers agree (ZIP_CHECKCONS). PyTorchStreamReader (miniz built with CRC checks
// disabled) would load a flipped byte inside a tensor silently. Costs one extra sequential read
// of the file (page-cached right after: ~20 ms for the 27 MiB demo checkpoint).
Status verify_zip_members(const std::string& path) {
  int code = 0;
  std::unique_ptr<zip_t, decltype(&zip_discard)> archive(
      zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code), &zip_discard);
  if (!archive) {
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    const std::string message = zip_message(&error);
    zip_error_fini(&error);
    return file_error(path, "not a valid zip archive (" + message + ")");
  }
  const zip_int64_t members = zip_get_num_entries(archive.get(), 0);
  std::vector<char> buffer(1 << 20);
  for (zip_int64_t i = 0; i < members; ++i) {
    const char* raw_name = zip_get_name(archive.get(), static_cast<zip_uint64_t>(i), 0);
    const std::string name = raw_name ? raw_name : "#" + std::to_string(i);
    std::unique_ptr<zip_file_t, decltype(&zip_fclose)> member(
        zip_fopen_index(archive.get(), static_cast<zip_uint64_t>(i), 0), &zip_fclose);
    if (!member) {
      return file_error(path, "zip member '" + name + "' cannot be read (" +
                                  zip_message(zip_get_error(archive.get())) + ")");
    }
    for (;;) {
      const zip_int64_t n = zip_fread(member.get(), buffer.data(), buffer.size());
      if (n == 0) break;
      if (n < 0) {
        zip_error_t* error = zip_file_get_error(member.get());
        if (zip_error_code_zip(error) == ZIP_ER_CRC) {
          return file_error(
              path, "zip member '" + name + "' fails its CRC-32 check: the file is corrupt");
        }
        return file_error(path,
                          "zip member '" + name + "' cannot be read (" + zip_message(error) + ")");
      }
    }
  }
  return {};
}
#endif

Result<TensorDict> to_tensor_dict(const ValuePtr& root, const std::string& path) {
  if (root->kind != Value::Kind::kDict)
    return file_error(path, "the pickled object is not a dict of tensors");
  const Value* dict = root.get();
  for (const char* wrapper : {"state_dict", "model"}) {
    for (const auto& [k, v] : root->dict)
      if (k->kind == Value::Kind::kString && k->s == wrapper && v->kind == Value::Kind::kDict) {
        dict = v.get();
        break;
      }
    if (dict != root.get()) break;
  }
  TensorDict out;
  for (const auto& [k, v] : dict->dict) {
    if (k->kind != Value::Kind::kString) return file_error(path, "a dict key is not a string");
    if (v->kind != Value::Kind::kTensor)
      return file_error(path, "entry '" + k->s + "' is not a tensor");
    out.entries.emplace_back(k->s, v->tensor);
  }
  if (out.entries.empty()) return file_error(path, "the dict holds no tensors");
  bool all_module = true;
  for (const auto& e : out.entries) all_module &= e.first.rfind("module.", 0) == 0;
  if (all_module)
    for (auto& e : out.entries) e.first = e.first.substr(7);
  return out;
}

std::string shape_string(c10::IntArrayRef shape) {
  std::string s = "[";
  for (std::size_t k = 0; k < shape.size(); ++k) s += (k ? "," : "") + std::to_string(shape[k]);
  return s + "]";
}

std::string join_limited(const std::vector<std::string>& names, std::size_t limit = 8) {
  std::string s;
  for (std::size_t k = 0; k < names.size() && k < limit; ++k) s += (k ? ", " : "") + names[k];
  if (names.size() > limit) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return s;
}

}  // namespace

const at::Tensor* TensorDict::find(const std::string& name) const {
  for (const auto& e : entries)
    if (e.first == name) return &e.second;
  return nullptr;
}

std::vector<std::string> TensorDict::names() const {
  std::vector<std::string> out;
  for (const auto& e : entries) out.push_back(e.first);
  return out;
}

Result<TensorDict> read_tensor_file(const std::string& path) {
  {
    // base's input hygiene first: a regular file within the checkpoint limit (a directory, FIFO
    // or /dev/zero is refused here, before PyTorchStreamReader opens the path).
    Result<InputFile> in = open_input_file(path, InputKind::kCheckpoint);
    if (!in.ok()) return make_error(in.error().code, "checkpoint " + in.error().message);
    char magic[4] = {0, 0, 0, 0};
    std::size_t got = 0;
    while (got < 4) {
      const ssize_t n = ::read(in->fd.get(), magic + got, 4 - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (got < 4) return file_error(path, "the file is too short to be a checkpoint");
    if (static_cast<uint8_t>(magic[0]) == 0x80)
      return file_error(path,
                        "legacy (pre-PyTorch-1.6, non-zip) torch.save format is not "
                        "supported; re-save it with a current PyTorch");
    if (std::memcmp(magic, "PK\x03\x04", 4) != 0)
      return file_error(path, "not a torch.save zip archive");
  }
#if defined(MVPD_HAVE_CHECKPOINT_INDEX)
  // CRC-32 of every member, and a member inflating beyond what its tensors need refused before
  // it is inflated (checkpoint_index.hpp).
  MVPD_TRY(verify_checkpoint_members(path));
#elif defined(MVPD_HAVE_LIBZIP)
  MVPD_TRY(verify_zip_members(path));
#endif
  try {
    caffe2::serialize::PyTorchStreamReader reader(path);
    if (reader.hasRecord("byteorder")) {
      at::DataPtr ptr;
      std::size_t n = 0;
      std::tie(ptr, n) = reader.getRecord("byteorder");
      std::string order(static_cast<const char*>(ptr.get()), n);
      if (order != "little") return file_error(path, "big-endian checkpoints are not supported");
    }
    if (!reader.hasRecord("data.pkl")) return file_error(path, "the archive has no data.pkl");
    at::DataPtr ptr;
    std::size_t n = 0;
    std::tie(ptr, n) = reader.getRecord("data.pkl");
    const std::string pickle(static_cast<const char*>(ptr.get()), n);
    Unpickler unpickler(pickle, reader);
    return to_tensor_dict(unpickler.run(), path);
  } catch (const PickleError& e) {
    return file_error(path, e.message);
  } catch (const std::exception& e) {
    // The archive is the input: a LibTorch failure reading it is a bad file (kInvalidInput),
    // except running out of memory.
    return classify_torch_exception(e, "checkpoint " + path + ": corrupt or unreadable archive",
                                    TorchOrigin::kInputData);
  }
}

Status validate_state_dict(const TensorDict& dict, const ModelConfig& config,
                           const std::string& path) {
  const auto layout = official_state_dict_layout(config);
  std::set<std::string> expected;
  std::vector<std::string> missing, misshaped, unexpected, wrong_type;
  for (const auto& spec : layout) {
    expected.insert(spec.name);
    const at::Tensor* t = dict.find(spec.name);
    if (!t) {
      missing.push_back(spec.name);
      continue;
    }
    const std::vector<int64_t> want(spec.shape.begin(), spec.shape.end());
    if (t->sizes().vec() != want)
      misshaped.push_back(spec.name + " " + shape_string(t->sizes()) +
                          " (model: " + shape_string(want) + ")");
    else if (!spec.integer && !at::isFloatingType(t->scalar_type()))
      wrong_type.push_back(spec.name);
  }
  for (const auto& e : dict.entries)
    if (!expected.count(e.first)) unexpected.push_back(e.first);
  if (missing.empty() && misshaped.empty() && unexpected.empty() && wrong_type.empty()) return {};
  std::string msg = "does not match the model config (";
  bool first = true;
  auto part = [&](const char* what, const std::vector<std::string>& names) {
    if (names.empty()) return;
    msg += (first ? "" : "; ") + std::string(what) + ": " + join_limited(names);
    first = false;
  };
  part("missing", missing);
  part("unexpected", unexpected);
  part("mis-shaped", misshaped);
  part("not floating point", wrong_type);
  return file_error(path, msg + ")");
}

}  // namespace mvpd::inference
