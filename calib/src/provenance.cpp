// Per-section provenance records (include/exc/core/machine_config.hpp SectionProvenance).
#include "exc/calib/joint_fit.hpp"

namespace exc::calib {

core::SectionProvenance joint_model_provenance(const JointFitResult& r, const std::string& data_sha256_hex,
                                               const std::string& date) {
  core::SectionProvenance p;
  p.date = date;
  p.source = "exc-fit-joints";
  p.input_digest = "sha256:" + data_sha256_hex;
  p.statistic = r.pwm_error_p95;
  for (std::size_t j = 0; j < 3; ++j) p.seconds_of_motion_s[j] = r.joints[j].seconds_of_motion;
  return p;
}

}  // namespace exc::calib
