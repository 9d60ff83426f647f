// lqdg-loop-count: runs N loop steps (or controller steps, or mixer calls) inside one
// non-inlined function, for callgrind to count: tools/scripts/count-loop-instructions.sh runs it with
// --toggle-collect on that function and divides the instruction count by N.
//   lqdg-loop-count loop|loop-float|inputs|inputs-float|controller|mixer [N]
// ("inputs" runs only the harness that stamps the next input, to subtract from "loop").
#include <cstdio>
#include <string_view>

#include "count_args.hpp"
#include "loop_inputs.hpp"
#include "lqdg/config/defaults.hpp"
#include "lqdg/control/mixer.hpp"

namespace {

template <typename S>
[[gnu::noinline]] void lqdg_count_loop_steps(lqdg::bench::ArmedLoop<S>& rig, long n) {
  for (long k = 0; k < n; ++k) rig.loop.step(rig.next(), rig.out);
}

/// The harness alone (stamping the next input): subtracted from the loop figure.
template <typename S>
[[gnu::noinline]] std::uint64_t lqdg_count_inputs_only(lqdg::bench::ArmedLoop<S>& rig, long n) {
  std::uint64_t sum = 0;
  for (long k = 0; k < n; ++k) sum += rig.next().now_us;
  return sum;
}

[[gnu::noinline]] double lqdg_count_controller_steps(lqdg::AxisController<double>& c, long n) {
  double u = 0, angle = 0.01;
  for (long k = 0; k < n; ++k) {
    u = c.update(lqdg::ControllerKind::lqdg, 0.1, angle, 0.0);
    c.integrate(false, false);
    angle += 1e-6 * u;
  }
  return u;
}

[[gnu::noinline]] double lqdg_count_mixer_calls(const lqdg::MixerParams<double>& p, long n) {
  double sum = 0;
  std::array<double, 3> u{0.1, -0.2, 0.05};
  for (long k = 0; k < n; ++k) {
    const auto out = lqdg::allocate(p, u);
    sum += out.omega[0];
    u[2] = -u[2];
  }
  return sum;
}

template <typename S>
int loop(long n, bool inputs_only) {
  static lqdg::bench::ArmedLoop<S> rig;
  if (inputs_only) {
    std::printf("%ld inputs stamped (%lu)\n", n,
                static_cast<unsigned long>(lqdg_count_inputs_only(rig, n)));
    return 0;
  }
  if (rig.loop.state() != lqdg::LoopState::armed) {
    std::fprintf(stderr, "lqdg-loop-count: the loop did not arm\n");
    return 1;
  }
  lqdg_count_loop_steps(rig, n);
  if (rig.loop.state() != lqdg::LoopState::armed) {
    std::fprintf(stderr, "lqdg-loop-count: the loop left ARMED (%s)\n",
                 lqdg::to_string(rig.out.telemetry.event.reason));
    return 1;
  }
  std::printf("%ld loop steps (%s), last ESC command %u\n", n, sizeof(S) == 4 ? "float" : "double",
              static_cast<unsigned>(rig.out.esc_command[0]));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const auto args = lqdg::bench::count_args(
      argc, argv, "lqdg-loop-count",
      {"loop", "loop-float", "inputs", "inputs-float", "controller", "mixer"});
  if (!args) return 2;
  const std::string_view what = args->mode;
  const long n = args->n;
  if (what == "loop") return loop<double>(n, false);
  if (what == "loop-float") return loop<float>(n, false);
  if (what == "inputs") return loop<double>(n, true);
  if (what == "inputs-float") return loop<float>(n, true);
  const auto setup = lqdg::make_loop_setup<double>(lqdg::default_rig_config());
  if (what == "controller") {
    lqdg::AxisController<double> c(setup.gains[0], setup.limits[0], setup.dt, setup.bumpless_tau_s,
                                   lqdg::ControllerKind::lqdg);
    c.reset(0.0, lqdg::ControllerKind::lqdg);
    std::printf("%ld controller steps, u = %g\n", n, lqdg_count_controller_steps(c, n));
    return 0;
  }
  // "mixer", the one mode left (count_args() takes no other)
  std::printf("%ld mixer calls, sum %g\n", n, lqdg_count_mixer_calls(setup.mixer, n));
  return 0;
}
