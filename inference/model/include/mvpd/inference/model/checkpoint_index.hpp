// What a torch.save checkpoint holds, read without LibTorch: the one interpreter of its data.pkl
// (names, dtypes, shapes and storage records of its tensors), every zip member's CRC-32, and the
// match against the model config's state-dict layout. inference/core's read_tensor_file reads the
// archive through index_checkpoint() and only turns the tensor descriptions into tensors;
// torch-free tools (`mvpctl config check`) verify a checkpoint in-process with
// verify_checkpoint_without_torch (tens of milliseconds) instead of starting the LibTorch helper
// (about 2 s of CPU for LibTorch's start-up alone).
//
// Torch-free header. Functions are thread-safe (no shared state) and block on file I/O.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/options/options.hpp"  // kCheckpointInput

namespace mvpd::inference {

// The element type of a storage (torch.FloatStorage, torch.HalfStorage, ...).
enum class StorageDtype {
  kFloat32,
  kFloat16,
  kFloat64,
  kBFloat16,
  kInt64,
  kInt32,
  kInt16,
  kInt8,
  kUInt8,
  kBool,
};

// One tensor of the pickled dict: where its bytes are and how they are viewed.
struct StoredTensor {
  std::string name;
  std::string storage_type;  // "torch.FloatStorage", "torch.HalfStorage", ...
  StorageDtype dtype = StorageDtype::kFloat32;
  int element_size = 0;   // bytes per element of the storage type
  bool floating = false;  // float, half, double, bfloat16
  std::vector<std::int64_t> shape;
  std::vector<std::int64_t> stride;
  std::int64_t offset = 0;         // in elements
  std::string storage_key;         // the zip record data/<key>
  std::int64_t storage_numel = 0;  // elements the storage holds
};

// One storage data.pkl references: the zip record data/<key> and what it must hold.
struct StorageRef {
  std::string key;
  StorageDtype dtype = StorageDtype::kFloat32;
  int element_size = 0;
  std::int64_t numel = 0;
  std::uint64_t bytes = 0;  // numel x element size (UINT64_MAX when that overflows)
};

// data.pkl interpreted: every storage it references (the state dict's and any other object's,
// e.g. an optimizer's) and the state dict's tensors, or why it is not a state dict.
struct PickledStateDict {
  std::vector<StorageRef> storages;   // first reference first
  Status dict;                        // kInvalidInput: well formed, but not a dict of tensors
  std::vector<StoredTensor> tensors;  // in file order, when dict.ok()
};

// Interprets data.pkl of a torch.save file (the opcodes torch.save emits for dicts of tensors;
// other objects become opaque). The state dict is a dict of tensors or one wrapped under
// 'state_dict' (or 'model'); a 'module.' prefix shared by every key is stripped. Checks that each
// view lies inside its storage's declared size. kInvalidInput with the problem (no file name: the
// caller adds it) when the pickle itself is malformed.
Result<PickledStateDict> interpret_checkpoint_pickle(std::string_view data_pkl);

// interpret_checkpoint_pickle, and its `dict` error when it is not a state dict: the tensors.
Result<std::vector<StoredTensor>> parse_state_dict_pickle(std::string_view data_pkl);

// Name, shape and floating-pointness of each tensor against official_state_dict_layout(config):
// the error (kInvalidInput, "checkpoint PATH: does not match the model config (missing: ...;
// unexpected: ...; mis-shaped: ...)") lists what differs. Shared with inference/core.
struct TensorShape {
  std::string name;
  std::vector<std::int64_t> shape;
  bool floating = false;
};
Status match_state_dict_layout(const std::vector<TensorShape>& tensors, const ModelConfig& config,
                               const std::string& path);

// True when this build can verify checkpoints without LibTorch (it has libzip).
bool can_verify_checkpoint_without_torch();

// The archive at `path` as far as a reader needs it before building tensors: input hygiene (a
// regular file within the checkpoint limit), a torch.save zip (not legacy); with libzip then
// data.pkl read first (at most 256 MiB) and interpreted, every member's declared inflated size
// against what it may hold (a storage record: what its tensors need; any other record: 1 MiB)
// before a byte of it is inflated (a decompression bomb is refused from its header), and every
// member's CRC-32 and header agreement. Without libzip (a stand-alone GPU build) only the first
// two: `members_verified` is false and the caller interprets data.pkl itself. Errors as below.
struct CheckpointIndex {
  bool members_verified = false;
  PickledStateDict pickle;  // when members_verified
};
Result<CheckpointIndex> index_checkpoint(const std::string& path);

// Everything a load would check short of building tensors: input hygiene (a regular file within
// the checkpoint limit), a torch.save zip (not legacy, little-endian), every member's CRC-32 and
// local/central header agreement (libzip), data.pkl interpreted, every storage record present and
// large enough, and the layout match against `config`. Returns the number of tensors. Errors
// (kInvalidInput, kNotFound, kIo; kUnavailable without libzip) name the file, and the member or
// entry at fault.
Result<std::size_t> verify_checkpoint_without_torch(const std::string& path,
                                                    const ModelConfig& config);

}  // namespace mvpd::inference
