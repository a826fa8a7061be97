// torch.save zip reader: the torch-free index (inference/model, checkpoint_index.hpp) checks the
// archive and interprets data.pkl; this turns the tensor descriptions it returns into tensors,
// reading the storage records through PyTorchStreamReader.
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/torch_error.hpp"

#include <ATen/Functions.h>
#include <c10/util/Exception.h>
#include <caffe2/serialize/inline_container.h>

#include "mvpd/inference/model/checkpoint_index.hpp"

#include <cstring>
#include <unordered_map>

namespace mvpd::inference {
namespace {

c10::ScalarType scalar_type(StorageDtype dtype) {
  switch (dtype) {
    case StorageDtype::kFloat32:
      return at::kFloat;
    case StorageDtype::kFloat16:
      return at::kHalf;
    case StorageDtype::kFloat64:
      return at::kDouble;
    case StorageDtype::kBFloat16:
      return at::kBFloat16;
    case StorageDtype::kInt64:
      return at::kLong;
    case StorageDtype::kInt32:
      return at::kInt;
    case StorageDtype::kInt16:
      return at::kShort;
    case StorageDtype::kInt8:
      return at::kChar;
    case StorageDtype::kUInt8:
      return at::kByte;
    case StorageDtype::kBool:
      return at::kBool;
  }
  return at::kFloat;
}

Error file_error(const std::string& path, const std::string& problem,
                 ErrorCode code = ErrorCode::kInvalidInput) {
  return make_error(code, "checkpoint " + path + ": " + problem);
}

// Every storage data.pkl references (as torch.load would, an optimizer's too) read from its record
// into a flat tensor, then the state dict's tensors as views of them: tensors that shared a storage
// in the file still share it.
Result<TensorDict> build_tensors(const PickledStateDict& pickled,
                                 caffe2::serialize::PyTorchStreamReader& reader,
                                 const std::string& path) {
  std::unordered_map<std::string, at::Tensor> storages;
  for (const StorageRef& ref : pickled.storages) {
    const std::string record = "data/" + ref.key;
    if (!reader.hasRecord(record))
      return file_error(path, "storage record " + record + " is missing");
    at::DataPtr ptr;
    std::size_t bytes = 0;
    std::tie(ptr, bytes) = reader.getRecord(record);
    auto flat = at::empty({ref.numel}, at::TensorOptions().dtype(scalar_type(ref.dtype)));
    const std::size_t need = static_cast<std::size_t>(ref.numel) * flat.element_size();
    if (bytes < need)
      return file_error(path, "storage record " + record + " holds " + std::to_string(bytes) +
                                  " bytes, expected " + std::to_string(need));
    if (need) std::memcpy(flat.data_ptr(), ptr.get(), need);
    storages.emplace(ref.key, std::move(flat));
  }
  TensorDict out;
  for (const StoredTensor& t : pickled.tensors)
    out.entries.emplace_back(t.name,
                             storages.at(t.storage_key).as_strided(t.shape, t.stride, t.offset));
  return out;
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
  // Input hygiene (a directory, FIFO or /dev/zero is refused before PyTorchStreamReader opens the
  // path), the header, and with libzip every member's CRC-32, a member inflating beyond what its
  // tensors need refused before it is inflated, and data.pkl interpreted.
  MVPD_ASSIGN_OR_RETURN(CheckpointIndex index, index_checkpoint(path));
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
    if (!index.members_verified) {
      // A build without libzip: data.pkl comes through PyTorchStreamReader, unverified.
      at::DataPtr ptr;
      std::size_t n = 0;
      std::tie(ptr, n) = reader.getRecord("data.pkl");
      auto pickled =
          interpret_checkpoint_pickle(std::string_view(static_cast<const char*>(ptr.get()), n));
      if (!pickled.ok()) return file_error(path, pickled.error().message);
      index.pickle = std::move(pickled).value();
    }
    if (!index.pickle.dict.ok()) return file_error(path, index.pickle.dict.error().message);
    return build_tensors(index.pickle, reader, path);
  } catch (const std::exception& e) {
    // The archive is the input: a LibTorch failure reading it is a bad file (kInvalidInput),
    // except running out of memory.
    return classify_torch_exception(e, "checkpoint " + path + ": corrupt or unreadable archive",
                                    TorchOrigin::kInputData);
  }
}

Status validate_state_dict(const TensorDict& dict, const ModelConfig& config,
                           const std::string& path) {
  std::vector<TensorShape> shapes;
  for (const auto& [name, tensor] : dict.entries)
    shapes.push_back({name, tensor.sizes().vec(), at::isFloatingType(tensor.scalar_type())});
  return match_state_dict_layout(shapes, config, path);
}

}  // namespace mvpd::inference
