// gdem-run: instantiations for contact.law = hertz_mindlin (same kn, kt, gamma's as hooke,
// scaled by sqrt(delta R_eff) inside the law; the time step is the Hookean one).
#include "registry.hpp"

namespace gdem_run {
void hertz_mindlin_entry::run(run_context& ctx) {
  const auto& c = ctx.su.cal;
  gdem::hertz_mindlin<T>::params p;
  p.kn = c.kn;
  p.kt = c.kt;
  p.gamma_n = c.gamma_n;
  p.gamma_t = c.gamma_t;
  p.mu_s = c.mu_s;
  p.lever = ctx.cfg.lever_arm == "radius" ? gdem::lever_arm::radius : gdem::lever_arm::proportional;
  start(ctx, gdem::hertz_mindlin<T>(p));
}
} // namespace gdem_run
