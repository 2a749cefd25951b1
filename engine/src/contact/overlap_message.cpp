#include "contact/overlap_message.h"

#include <algorithm>
#include <sstream>

namespace runout::engine {

std::string overlapMessage(const char* hint, double overlap, double limit, double v_n, double m_eff,
                           double k_n) {
  std::ostringstream os;
  os.precision(3);
  os << hint << "; overlap " << overlap << " m against an allowed " << limit << " m, normal approach speed "
     << std::max(0.0, v_n) << " m/s";
  const double k = (m_eff * std::max(0.0, v_n) * v_n + k_n * overlap * overlap) / (limit * limit);
  if (k > k_n) os << ": about k_n_N_m >= " << k << " (now " << k_n << ") would hold it";
  return os.str();
}

}  // namespace runout::engine
