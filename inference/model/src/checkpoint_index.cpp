// Torch-free reading of torch.save archives: the pickle interpreter, which keeps tensors as
// descriptions (storage record, dtype, shape, stride, offset) that inference/core turns into
// tensors, and libzip for the archive (every member's CRC-32). Only the opcodes and globals
// torch.save emits for dicts of tensors are understood; anything else becomes an opaque object
// (harmless inside e.g. an optimizer entry) or an error.
#include "mvpd/inference/model/checkpoint_index.hpp"

#include <unistd.h>

#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>

#include "mvpd/base/input_file.hpp"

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
  std::int64_t i = 0;
  double f = 0;
  std::string s;  // string / bytes / global "module.name"
  std::vector<ValuePtr> items;
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;
  StoredTensor tensor;  // kTensor; kStorage: storage_type, element_size, key, numel only
};

struct PickleError {
  std::string message;
};

struct StorageType {
  StorageDtype dtype;
  int element_size;
  bool floating;
};

StorageType storage_type(const std::string& global) {
  using D = StorageDtype;
  static const std::map<std::string, StorageType> kTypes = {
      {"torch.FloatStorage", {D::kFloat32, 4, true}},
      {"torch.HalfStorage", {D::kFloat16, 2, true}},
      {"torch.DoubleStorage", {D::kFloat64, 8, true}},
      {"torch.BFloat16Storage", {D::kBFloat16, 2, true}},
      {"torch.LongStorage", {D::kInt64, 8, false}},
      {"torch.IntStorage", {D::kInt32, 4, false}},
      {"torch.ShortStorage", {D::kInt16, 2, false}},
      {"torch.CharStorage", {D::kInt8, 1, false}},
      {"torch.ByteStorage", {D::kUInt8, 1, false}},
      {"torch.BoolStorage", {D::kBool, 1, false}}};
  auto it = kTypes.find(global);
  if (it == kTypes.end()) throw PickleError{"unsupported storage type " + global};
  return it->second;
}

std::vector<std::int64_t> int_list(const ValuePtr& v, const char* what) {
  if (!v || (v->kind != Value::Kind::kTuple && v->kind != Value::Kind::kList))
    throw PickleError{std::string("tensor ") + what + " is not a tuple"};
  std::vector<std::int64_t> out;
  for (const auto& e : v->items) {
    if (e->kind != Value::Kind::kInt)
      throw PickleError{std::string("tensor ") + what + " entry is not an integer"};
    out.push_back(e->i);
  }
  return out;
}

// Values a data.pkl may create: a state dict's pickle has a few per tensor (the ResNet-50 model's:
// ~10^4); the cap bounds the memory a hostile file can make this take (~300 bytes each).
constexpr std::size_t kMaxPickleValues = std::size_t{1} << 20;

class Unpickler {
 public:
  explicit Unpickler(std::string_view data) : data_(data) {}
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
      const auto op = static_cast<std::uint8_t>(data_[pos_++]);
      switch (op) {
        case 0x80:  // PROTO
          read(1);
          break;
        case 0x95:  // FRAME
          read(8);
          break;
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
        case 0x94:  // MEMOIZE
          memo_[memo_.size()] = top();
          break;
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
        case 'T':
        case 'B':
          push_string(u32());
          break;
        case 0x8c:
        case 'U':
        case 'C':
          push_string(u8());
          break;
        case 0x8d:
          push_string(static_cast<std::size_t>(u64()));
          break;
        case 'K':
          push_int(static_cast<std::int64_t>(u8()));
          break;
        case 'M':
          push_int(static_cast<std::int64_t>(u16()));
          break;
        case 'J':
          push_int(static_cast<std::int32_t>(u32()));
          break;
        case 0x8a: {  // LONG1
          const std::size_t n = u8();
          const std::string_view bytes = read(n);
          if (n > 8) throw PickleError{"integer wider than 64 bits"};
          std::uint64_t v = 0;
          for (std::size_t k = 0; k < n; ++k)
            v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(bytes[k])) << (8 * k);
          if (n > 0 && n < 8 && (static_cast<std::uint8_t>(bytes[n - 1]) & 0x80))
            v -= std::uint64_t{1} << (8 * n);
          push_int(static_cast<std::int64_t>(v));
          break;
        }
        case 'G': {
          const std::string_view b = read(8);
          std::uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<std::uint8_t>(b[k]);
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
        case 'b':  // BUILD: state ignored (OrderedDict _metadata, object state)
          pop();
          break;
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
  std::string_view read(std::size_t n) {
    if (n > data_.size() - pos_) throw PickleError{"data.pkl is truncated"};
    std::string_view out = data_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  std::uint64_t le(std::size_t n) {
    const std::string_view b = read(n);
    std::uint64_t v = 0;
    for (std::size_t k = 0; k < n; ++k)
      v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(b[k])) << (8 * k);
    return v;
  }
  std::size_t u8() { return static_cast<std::size_t>(le(1)); }
  std::size_t u16() { return static_cast<std::size_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string line() {
    const auto end = data_.find('\n', pos_);
    if (end == std::string_view::npos) throw PickleError{"data.pkl is truncated"};
    std::string out(data_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return out;
  }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  void push_int(std::int64_t i) {
    auto v = make(Value::Kind::kInt);
    v->i = i;
    push(v);
  }
  void push_string(std::size_t n) {
    auto v = make(Value::Kind::kString);
    v->s = std::string(read(n));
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
      const std::int64_t offset = args->items[1]->i;
      const auto size = int_list(args->items[2], "size");
      const auto stride = int_list(args->items[3], "stride");
      if (size.size() != stride.size())
        throw PickleError{"tensor size and stride have different lengths"};
      // The furthest element the view reaches, with overflow and negative values refused (a
      // mutated file must not make the loader read past the storage).
      if (offset < 0) throw PickleError{"tensor storage offset is negative"};
      bool empty = false;
      for (std::size_t k = 0; k < size.size(); ++k) {
        if (size[k] < 0 || stride[k] < 0) throw PickleError{"tensor size or stride is negative"};
        if (size[k] == 0) empty = true;
      }
      if (!empty) {
        std::int64_t last = offset;
        for (std::size_t k = 0; k < size.size(); ++k) {
          std::int64_t step = 0;
          if (__builtin_mul_overflow(size[k] - 1, stride[k], &step) ||
              __builtin_add_overflow(last, step, &last))
            throw PickleError{"tensor extends past the end of its storage"};
        }
        if (last >= storage->tensor.storage_numel)
          throw PickleError{"tensor extends past the end of its storage"};
      }
      auto v = make(Value::Kind::kTensor);
      v->tensor = storage->tensor;
      v->tensor.shape = size;
      v->tensor.stride = stride;
      v->tensor.offset = offset;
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
        pid->items[0]->kind != Value::Kind::kString || pid->items[0]->s != "storage" ||
        pid->items[2]->kind != Value::Kind::kString || pid->items[4]->kind != Value::Kind::kInt)
      throw PickleError{"unsupported persistent id (expected a storage)"};
    const StorageType type = storage_type(pid->items[1]->s);
    const std::string key = pid->items[2]->s;
    const std::int64_t numel = pid->items[4]->i;
    if (numel < 0) throw PickleError{"storage data/" + key + " has a negative size"};
    auto cached = storages_.find(key);
    if (cached != storages_.end()) return cached->second;
    auto v = make(Value::Kind::kStorage);
    v->tensor.storage_type = pid->items[1]->s;
    v->tensor.dtype = type.dtype;
    v->tensor.element_size = type.element_size;
    v->tensor.floating = type.floating;
    v->tensor.storage_key = key;
    v->tensor.storage_numel = numel;
    storages_[key] = v;
    storage_order_.push_back(v);
    return v;
  }

  std::string_view data_;
  std::size_t pos_ = 0;

 public:
  // Every storage referenced, first reference first, after run().
  std::vector<StorageRef> storages() const {
    std::vector<StorageRef> out;
    for (const ValuePtr& v : storage_order_) {
      StorageRef ref;
      ref.key = v->tensor.storage_key;
      ref.dtype = v->tensor.dtype;
      ref.element_size = v->tensor.element_size;
      ref.numel = v->tensor.storage_numel;
      if (__builtin_mul_overflow(static_cast<std::uint64_t>(ref.numel),
                                 static_cast<std::uint64_t>(ref.element_size), &ref.bytes))
        ref.bytes = UINT64_MAX;
      out.push_back(std::move(ref));
    }
    return out;
  }

 private:
  std::vector<ValuePtr> stack_;
  std::unordered_map<std::size_t, ValuePtr> memo_;
  std::unordered_map<std::string, ValuePtr> storages_;
  std::vector<ValuePtr> storage_order_;
  std::vector<ValuePtr> values_;
};

Result<std::vector<StoredTensor>> to_tensor_list(const ValuePtr& root) {
  if (root->kind != Value::Kind::kDict)
    return make_error(ErrorCode::kInvalidInput, "the pickled object is not a dict of tensors");
  const Value* dict = root.get();
  for (const char* wrapper : {"state_dict", "model"}) {
    for (const auto& [k, v] : root->dict)
      if (k->kind == Value::Kind::kString && k->s == wrapper && v->kind == Value::Kind::kDict) {
        dict = v.get();
        break;
      }
    if (dict != root.get()) break;
  }
  std::vector<StoredTensor> out;
  for (const auto& [k, v] : dict->dict) {
    if (k->kind != Value::Kind::kString)
      return make_error(ErrorCode::kInvalidInput, "a dict key is not a string");
    if (v->kind != Value::Kind::kTensor)
      return make_error(ErrorCode::kInvalidInput, "entry '" + k->s + "' is not a tensor");
    out.push_back(v->tensor);
    out.back().name = k->s;
  }
  if (out.empty()) return make_error(ErrorCode::kInvalidInput, "the dict holds no tensors");
  bool all_module = true;
  for (const auto& e : out) all_module &= e.name.rfind("module.", 0) == 0;
  if (all_module)
    for (auto& e : out) e.name = e.name.substr(7);
  return out;
}

std::string shape_string(const std::vector<std::int64_t>& shape) {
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

Error file_error(const std::string& path, const std::string& problem,
                 ErrorCode code = ErrorCode::kInvalidInput) {
  return make_error(code, "checkpoint " + path + ": " + problem);
}

}  // namespace

Result<PickledStateDict> interpret_checkpoint_pickle(std::string_view data_pkl) {
  try {
    Unpickler unpickler(data_pkl);
    const ValuePtr root = unpickler.run();
    PickledStateDict out;
    out.storages = unpickler.storages();
    Result<std::vector<StoredTensor>> tensors = to_tensor_list(root);
    if (tensors.ok())
      out.tensors = std::move(tensors).value();
    else
      out.dict = std::move(tensors).error();
    return out;
  } catch (const PickleError& e) {
    return make_error(ErrorCode::kInvalidInput, e.message);
  }
}

Result<std::vector<StoredTensor>> parse_state_dict_pickle(std::string_view data_pkl) {
  MVPD_ASSIGN_OR_RETURN(PickledStateDict pickled, interpret_checkpoint_pickle(data_pkl));
  if (!pickled.dict.ok()) return pickled.dict.error();
  return std::move(pickled.tensors);
}

namespace {

// Input hygiene and the torch.save header: the checkpoint opened for the zip reader.
Result<InputFile> open_checkpoint(const std::string& path) {
  Result<InputFile> in = open_input_file(path, kCheckpointInput);
  if (!in.ok()) return make_error(in.error().code, "checkpoint " + in.error().message);
  char magic[4] = {0, 0, 0, 0};
  if (::pread(in->fd.get(), magic, 4, 0) != 4)
    return file_error(path, "the file is too short to be a checkpoint");
  if (static_cast<std::uint8_t>(magic[0]) == 0x80)
    return file_error(path,
                      "legacy (pre-PyTorch-1.6, non-zip) torch.save format is not supported; "
                      "re-save it with a current PyTorch");
  if (std::memcmp(magic, "PK\x03\x04", 4) != 0)
    return file_error(path, "not a torch.save zip archive");
  return in;
}

}  // namespace

Status match_state_dict_layout(const std::vector<TensorShape>& tensors, const ModelConfig& config,
                               const std::string& path) {
  const auto layout = official_state_dict_layout(config);
  std::map<std::string, const TensorShape*> by_name;
  for (const auto& t : tensors) by_name.emplace(t.name, &t);
  std::set<std::string> expected;
  std::vector<std::string> missing, misshaped, unexpected, wrong_type;
  for (const auto& spec : layout) {
    expected.insert(spec.name);
    auto it = by_name.find(spec.name);
    if (it == by_name.end()) {
      missing.push_back(spec.name);
      continue;
    }
    const std::vector<std::int64_t> want(spec.shape.begin(), spec.shape.end());
    if (it->second->shape != want)
      misshaped.push_back(spec.name + " " + shape_string(it->second->shape) +
                          " (model: " + shape_string(want) + ")");
    else if (!spec.integer && !it->second->floating)
      wrong_type.push_back(spec.name);
  }
  for (const auto& t : tensors)
    if (!expected.count(t.name)) unexpected.push_back(t.name);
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

#ifdef MVPD_HAVE_LIBZIP

bool can_verify_checkpoint_without_torch() {
  return true;
}

namespace {

// data.pkl of a state dict is kilobytes (the ResNet-50 model's: ~60 KiB); a member claiming
// more is not read into memory.
constexpr std::uint64_t kPickleLimit = 256ull << 20;
// The other records torch.save writes besides data.pkl and the storages (version, byteorder,
// .data/serialization_id, ...) hold a few bytes each.
constexpr std::uint64_t kSmallRecordLimit = 1ull << 20;

using Archive = std::unique_ptr<zip_t, decltype(&zip_discard)>;
using Member = std::unique_ptr<zip_file_t, decltype(&zip_fclose)>;

// Reads member `index` whole (CRC-32 checked by libzip at its end), refusing it once more than
// `limit` bytes come out (`out` == nullptr: read and discard).
Status read_member(zip_t* archive, zip_uint64_t index, const std::string& path, std::string* out,
                   std::uint64_t limit) {
  const char* raw_name = zip_get_name(archive, index, 0);
  const std::string name = raw_name ? raw_name : "#" + std::to_string(index);
  Member member(zip_fopen_index(archive, index, 0), &zip_fclose);
  if (!member) {
    return file_error(path, "zip member '" + name + "' cannot be read (" +
                                zip_error_strerror(zip_get_error(archive)) + ")");
  }
  std::vector<char> buffer(1 << 20);
  std::uint64_t total = 0;
  for (;;) {
    const zip_int64_t n = zip_fread(member.get(), buffer.data(), buffer.size());
    if (n == 0) break;
    if (n < 0) {
      zip_error_t* error = zip_file_get_error(member.get());
      if (zip_error_code_zip(error) == ZIP_ER_CRC) {
        return file_error(path,
                          "zip member '" + name + "' fails its CRC-32 check: the file is corrupt");
      }
      return file_error(
          path, "zip member '" + name + "' cannot be read (" + zip_error_strerror(error) + ")");
    }
    total += static_cast<std::uint64_t>(n);
    if (total > limit)
      return file_error(path, "zip member '" + name + "' inflates to more than the " +
                                  std::to_string(limit) + " bytes it may hold");
    if (out != nullptr) out->append(buffer.data(), static_cast<std::size_t>(n));
  }
  return {};
}

// What a checkpoint's zip holds once every member has been checked.
struct ZipIndex {
  std::string prefix;                         // the top folder every record is under ("name/")
  PickledStateDict pickled;                   // data.pkl, interpreted
  std::map<std::string, zip_uint64_t> sizes;  // member name -> uncompressed size
};

// The hygiene-checked zip at `path`, members verified: data.pkl is read first and interpreted
// for the storages it references; then every member's declared size is compared with what it
// may hold (a storage record: its numel x element size; data.pkl: kPickleLimit; anything else:
// kSmallRecordLimit) before a byte of it is inflated, and every member is read through libzip
// (CRC-32) with that bound. torch.save writes members stored, so a member that inflates beyond
// its tensors is a decompression bomb or a damaged file either way.
Result<ZipIndex> index_zip(const std::string& path) {
  MVPD_ASSIGN_OR_RETURN(InputFile in, open_checkpoint(path));

  // libzip takes the descriptor that passed the hygiene checks (no second open of the path).
  const int fd = ::dup(in.fd.get());
  if (fd < 0) return file_error(path, "cannot duplicate its descriptor", ErrorCode::kIo);
  int code = 0;
  Archive archive(zip_fdopen(fd, ZIP_RDONLY | ZIP_CHECKCONS, &code), &zip_discard);
  if (!archive) {
    ::close(fd);
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    const std::string message = zip_error_strerror(&error);
    zip_error_fini(&error);
    return file_error(path, "not a valid zip archive (" + message + ")");
  }

  // torch.save puts every record under one top folder (named after the file when it was saved).
  ZipIndex index;
  const zip_int64_t members = zip_get_num_entries(archive.get(), 0);
  zip_int64_t pickle_index = -1;
  for (zip_int64_t i = 0; i < members; ++i) {
    zip_stat_t st;
    if (zip_stat_index(archive.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 ||
        !(st.valid & ZIP_STAT_NAME) || !(st.valid & ZIP_STAT_SIZE)) {
      return file_error(path, "zip member #" + std::to_string(i) + " has no name or size");
    }
    const std::string name = st.name;
    index.sizes[name] = st.size;
    const auto slash = name.find('/');
    if (slash != std::string::npos && name.compare(slash, std::string::npos, "/data.pkl") == 0) {
      index.prefix = name.substr(0, slash + 1);
      pickle_index = i;
    }
  }
  if (pickle_index < 0) return file_error(path, "the archive has no data.pkl");
  const std::string pickle_name = index.prefix + "data.pkl";
  if (index.sizes[pickle_name] > kPickleLimit)
    return file_error(path, "zip member '" + pickle_name + "' declares " +
                                std::to_string(index.sizes[pickle_name]) +
                                " bytes, more than the " + std::to_string(kPickleLimit) +
                                " a state dict's data.pkl may hold");
  std::string pickle;
  MVPD_TRY(read_member(archive.get(), static_cast<zip_uint64_t>(pickle_index), path, &pickle,
                       kPickleLimit));
  auto pickled = interpret_checkpoint_pickle(pickle);
  if (!pickled.ok()) return file_error(path, pickled.error().message);
  index.pickled = std::move(pickled).value();
  std::map<std::string, std::uint64_t> storage_bytes;
  for (const StorageRef& ref : index.pickled.storages) storage_bytes[ref.key] = ref.bytes;

  const std::string data_prefix = index.prefix + "data/";
  for (zip_int64_t i = 0; i < members; ++i) {
    if (i == pickle_index) continue;
    const std::string name = zip_get_name(archive.get(), static_cast<zip_uint64_t>(i), 0);
    std::uint64_t limit = kSmallRecordLimit;
    std::string what = "a record other than data.pkl and the tensors' storages";
    if (name.rfind(data_prefix, 0) == 0) {
      auto it = storage_bytes.find(name.substr(data_prefix.size()));
      if (it != storage_bytes.end()) {
        limit = it->second;
        what = "its tensors need";
      }
    }
    const zip_uint64_t declared = index.sizes[name];
    if (declared > limit) {
      return file_error(path, "zip member '" + name + "' declares " + std::to_string(declared) +
                                  " bytes inflated, more than the " + std::to_string(limit) + " " +
                                  what + (what[0] == 'i' ? "" : " may hold") +
                                  ": refused before inflating (a decompression bomb or a "
                                  "damaged file)");
    }
    MVPD_TRY(read_member(archive.get(), static_cast<zip_uint64_t>(i), path, nullptr, limit));
  }
  return index;
}

}  // namespace

Result<CheckpointIndex> index_checkpoint(const std::string& path) {
  MVPD_ASSIGN_OR_RETURN(ZipIndex index, index_zip(path));
  CheckpointIndex out;
  out.members_verified = true;
  out.pickle = std::move(index.pickled);
  return out;
}

Result<std::size_t> verify_checkpoint_without_torch(const std::string& path,
                                                    const ModelConfig& config) {
  MVPD_ASSIGN_OR_RETURN(ZipIndex index, index_zip(path));
  const std::string& prefix = index.prefix;
  const auto& sizes = index.sizes;
  auto order = sizes.find(prefix + "byteorder");
  if (order != sizes.end()) {
    // Read again (it was verified above): a few bytes.
    int code = 0;
    Archive archive(zip_open(path.c_str(), ZIP_RDONLY, &code), &zip_discard);
    std::string value;
    if (archive) {
      const zip_int64_t at = zip_name_locate(archive.get(), order->first.c_str(), 0);
      if (at >= 0)
        MVPD_TRY(read_member(archive.get(), static_cast<zip_uint64_t>(at), path, &value, 64));
    }
    if (value != "little") return file_error(path, "big-endian checkpoints are not supported");
  }

  if (!index.pickled.dict.ok()) return file_error(path, index.pickled.dict.error().message);
  const std::vector<StoredTensor>& tensors = index.pickled.tensors;
  std::vector<TensorShape> shapes;
  for (const StoredTensor& t : tensors) {
    const std::string record = prefix + "data/" + t.storage_key;
    auto it = sizes.find(record);
    if (it == sizes.end())
      return file_error(path, "storage record data/" + t.storage_key + " is missing");
    std::uint64_t need = 0;
    if (__builtin_mul_overflow(static_cast<std::uint64_t>(t.storage_numel),
                               static_cast<std::uint64_t>(t.element_size), &need) ||
        it->second < need) {
      return file_error(path, "storage record data/" + t.storage_key + " holds " +
                                  std::to_string(it->second) + " bytes, expected " +
                                  std::to_string(t.storage_numel) + " elements of " +
                                  std::to_string(t.element_size) + " bytes");
    }
    shapes.push_back({t.name, t.shape, t.floating});
  }
  MVPD_TRY(match_state_dict_layout(shapes, config, path));
  return tensors.size();
}

#else

bool can_verify_checkpoint_without_torch() {
  return false;
}

Result<CheckpointIndex> index_checkpoint(const std::string& path) {
  MVPD_TRY(open_checkpoint(path));
  return CheckpointIndex{};
}

Result<std::size_t> verify_checkpoint_without_torch(const std::string& path, const ModelConfig&) {
  return file_error(path, "this build has no libzip: cannot verify without LibTorch",
                    ErrorCode::kUnavailable);
}

#endif

}  // namespace mvpd::inference
