// gdem-run: instantiations for contact.law = frictionless.
#include "registry.hpp"

namespace gdem_run {
void frictionless_entry::run(run_context& ctx) {
  start(ctx, gdem::frictionless<T>({ctx.su.cal.kn, ctx.su.cal.gamma_n}));
}
} // namespace gdem_run
