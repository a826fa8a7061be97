#include "mvpd/inference/model_init.hpp"

#include <ATen/ATen.h>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {

Status write_initialized_checkpoint(const std::string& model_config_path, std::uint64_t seed,
                                    bool half, const std::string& out_path) {
  MVPD_ASSIGN_OR_RETURN(ModelConfig config, load_official_config(model_config_path));
  MVPD_ASSIGN_OR_RETURN(TensorDict dict, initialized_state_dict(config, seed, half));
  MVPD_TRY(validate_state_dict(dict, config, out_path));
  return write_tensor_file(out_path, dict);
}

Status convert_checkpoint(const std::string& model_config_path, const std::string& in_path,
                          bool half, const std::string& out_path) {
  MVPD_ASSIGN_OR_RETURN(ModelConfig config, load_official_config(model_config_path));
  MVPD_ASSIGN_OR_RETURN(TensorDict dict, read_tensor_file(in_path));
  MVPD_TRY(validate_state_dict(dict, config, in_path));
  MVPD_TRY(torch_guard(in_path + ": cannot convert", [&]() -> Status {
    for (auto& [name, t] : dict.entries)
      if (t.is_floating_point()) t = t.to(half ? at::kHalf : at::kFloat);
    return {};
  }));
  return write_tensor_file(out_path, dict);
}

Result<std::size_t> verify_checkpoint(const std::string& model_config_path,
                                      const std::string& checkpoint_path) {
  MVPD_ASSIGN_OR_RETURN(ModelConfig config, load_official_config(model_config_path));
  MVPD_ASSIGN_OR_RETURN(TensorDict dict, read_tensor_file(checkpoint_path));
  MVPD_TRY(validate_state_dict(dict, config, checkpoint_path));
  return dict.entries.size();
}

}  // namespace mvpd::inference
