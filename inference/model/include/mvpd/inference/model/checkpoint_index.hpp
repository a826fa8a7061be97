// What a torch.save checkpoint holds, read without LibTorch: the names, dtypes, shapes and storage
// records of its tensors (from data.pkl), every zip member's CRC-32, and the match against the
// model config's state-dict layout. For torch-free tools: `mvpctl config check` verifies the
// checkpoint a rig names in-process with this (tens of milliseconds) instead of starting the
// LibTorch helper (about 2 s of CPU for LibTorch's start-up alone). Loading the tensors themselves
// stays with inference/core (read_tensor_file).
//
// Torch-free header. Functions are thread-safe (no shared state) and block on file I/O.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"

namespace mvpd::inference {

// One tensor of the pickled dict: where its bytes are and how they are viewed.
struct StoredTensor {
  std::string name;
  std::string storage_type;  // "torch.FloatStorage", "torch.HalfStorage", ...
  int element_size = 0;      // bytes per element of the storage type
  bool floating = false;     // float, half, double, bfloat16
  std::vector<std::int64_t> shape;
  std::vector<std::int64_t> stride;
  std::int64_t offset = 0;         // in elements
  std::string storage_key;         // the zip record data/<key>
  std::int64_t storage_numel = 0;  // elements the storage holds
};

// Interprets data.pkl of a torch.save file (the opcodes torch.save emits for dicts of tensors;
// other objects become opaque) into its tensors, in file order. Accepts a dict of tensors or one
// wrapped under 'state_dict' (or 'model'); strips a 'module.' prefix shared by every key. Checks
// that each view lies inside its storage's declared size. kInvalidInput with the problem (no file
// name: the caller adds it) for anything else.
Result<std::vector<StoredTensor>> parse_state_dict_pickle(std::string_view data_pkl);

// Every storage data.pkl references (the state dict's and any other object's, e.g. an
// optimizer's), by record key: the bytes the record must hold (numel x element size).
// kInvalidInput as parse_state_dict_pickle.
Result<std::map<std::string, std::uint64_t>> storage_sizes_in_pickle(std::string_view data_pkl);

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

// The archive's members checked without interpreting the state dict: input hygiene, a torch.save
// zip, data.pkl read first (at most 256 MiB) and its storages listed, then every member's
// declared inflated size against what it may hold (a storage record: what its tensors need; any
// other record: 1 MiB) before a byte of it is inflated (a decompression bomb is refused from its
// header), and every member's CRC-32 and header agreement. Used by inference/core before
// PyTorchStreamReader reads the file. Errors as below; kUnavailable without libzip.
Status verify_checkpoint_members(const std::string& path);

// Everything a load would check short of building tensors: input hygiene (a regular file within
// the checkpoint limit), a torch.save zip (not legacy, little-endian), every member's CRC-32 and
// local/central header agreement (libzip), data.pkl interpreted, every storage record present and
// large enough, and the layout match against `config`. Returns the number of tensors. Errors
// (kInvalidInput, kNotFound, kIo; kUnavailable without libzip) name the file, and the member or
// entry at fault.
Result<std::size_t> verify_checkpoint_without_torch(const std::string& path,
                                                    const ModelConfig& config);

}  // namespace mvpd::inference
