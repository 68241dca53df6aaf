// gdem-run: instantiations for contact.law = frictionless.
#include "driver.hpp"

namespace gdem_run {
void run_frictionless(run_context& ctx) {
  run_neighbour(ctx, gdem::frictionless<T>({ctx.su.cal.kn, ctx.su.cal.gamma_n}));
}
} // namespace gdem_run
