#pragma once
// Which chart (the pair of maps x [+] d and a [-] b) a variable uses.
//   TraditionalGlobal: vectors additive, R = Exp(dtheta) R_bar            (P2 eq. 35)
//   TraditionalLocal:  vectors additive, R = R_bar Exp(dtheta)            (P1 Sec. III)
//   RightInvariant:    X = exp(xi) X_bar on SE_2(3) (or SE(3) for poses)  (P2 eq. 21)
#include <stdexcept>
#include <string>

namespace slamlens::manifold {

enum class ChartKind { TraditionalGlobal, TraditionalLocal, RightInvariant };

inline ChartKind parse_chart_kind(const std::string& name) {
  if (name == "traditional_global") return ChartKind::TraditionalGlobal;
  if (name == "traditional_local") return ChartKind::TraditionalLocal;
  if (name == "right_invariant") return ChartKind::RightInvariant;
  throw std::invalid_argument("unknown chart kind '" + name +
                              "': expected 'traditional_global', 'traditional_local' or 'right_invariant'");
}

inline const char* to_string(ChartKind kind) {
  switch (kind) {
    case ChartKind::TraditionalGlobal: return "traditional_global";
    case ChartKind::TraditionalLocal: return "traditional_local";
    case ChartKind::RightInvariant: return "right_invariant";
  }
  return "?";
}

}  // namespace slamlens::manifold
