#pragma once
// The transcriptions of an OCP into an NLP, by name: one table for every place
// that reads a transcription (scenario files, --transcription, backend configs).
#include "core/option_table.hpp"

namespace ocplab::core {

enum class TranscriptionKind { multiple_shooting, collocation, single_shooting };

/// multiple_shooting (alias ms), collocation (alias hermite_simpson), single_shooting (alias ss).
inline const EnumTable<TranscriptionKind>& transcription_table() {
  using K = TranscriptionKind;
  static const EnumTable<K> table("transcription",
                                  {{K::multiple_shooting, "multiple_shooting"},
                                   {K::collocation, "collocation"},
                                   {K::single_shooting, "single_shooting"}},
                                  {{K::multiple_shooting, "ms"}, {K::collocation, "hermite_simpson"}, {K::single_shooting, "ss"}});
  return table;
}

}  // namespace ocplab::core
