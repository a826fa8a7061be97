#include "mvpd/inference/model_init.hpp"

#include "mvpd/inference/checkpoint_writer.hpp"
#include "mvpd/inference/official_config.hpp"

namespace mvpd::inference {

Status write_initialized_checkpoint(const std::string& model_config_path, std::uint64_t seed,
                                    bool half, const std::string& out_path) {
  MVPD_ASSIGN_OR_RETURN(ModelConfig config, load_official_config(model_config_path));
  MVPD_ASSIGN_OR_RETURN(TensorDict dict, initialized_state_dict(config, seed, half));
  MVPD_TRY(validate_state_dict(dict, config, out_path));
  return write_tensor_file(out_path, dict);
}

}  // namespace mvpd::inference
