// gdem-run: instantiations for contact.law = hooke (one translation unit per law).
#include "driver.hpp"

namespace gdem_run {
void run_hooke(run_context& ctx) {
  const auto lever =
      ctx.cfg.lever_arm == "radius" ? gdem::lever_arm::radius : gdem::lever_arm::proportional;
  run_neighbour(ctx, gdem::hooke<T>(gdem::to_hooke_params(ctx.su.cal, lever)));
}
} // namespace gdem_run
