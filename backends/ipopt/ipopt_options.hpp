#pragma once
// Internal to backends/ipopt: writing IpoptOptions into Ipopt's OptionsList.  Include only
// from backends/ipopt/*.cpp (it pulls in Ipopt's headers).
#include <IpOptionsList.hpp>
#include <string>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/ipopt/ipopt_tnlp.hpp"

namespace ocplab::backends::detail {

/// Sets the typed fields (hessian_approximation as `hessian_approximation`, the one actually
/// used), the warm-start options (when warm_multipliers) and then `extra`, in that order. `journal`
/// must be attached to the OptionsList's Journalist: Ipopt explains a rejected option only there.
/// On failure returns false with *error = "<field>: <reason>".
bool apply_options(Ipopt::OptionsList& list, const IpoptOptions& options,
                   const std::string& hessian_approximation, bool warm_multipliers,
                   const CaptureJournal& journal, std::string* error);

/// Sets only `extra` (used by IpoptOptions::is_valid on a scratch registry).
bool apply_extra_options(Ipopt::OptionsList& list, const IpoptOptions& options,
                         const CaptureJournal& journal, std::string* error);

}  // namespace ocplab::backends::detail
