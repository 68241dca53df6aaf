// gdem-run: instantiations for contact.law = hooke (one translation unit per law).
#include "registry.hpp"

namespace gdem_run {
void hooke_entry::run(run_context& ctx) {
  const auto lever =
      ctx.cfg.lever_arm == "radius" ? gdem::lever_arm::radius : gdem::lever_arm::proportional;
  start(ctx, gdem::hooke<T>(gdem::to_hooke_params(ctx.su.cal, lever)));
}
} // namespace gdem_run
