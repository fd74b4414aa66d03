#pragma once
// Shards of a sweep or a Monte Carlo campaign (`--shard K/M`): item i belongs to shard K
// of M when i % M == K - 1, so M array tasks of a cluster job cover every item once.
#include <string>
#include <utility>
#include <vector>

namespace ocplab::control {

/// Shard "K/M" (1 <= K <= M).  Throws ValidationError("--shard") for anything else.
std::pair<int, int> parse_shard(const std::string& text);

/// Whether item `index` belongs to shard K of M.
inline bool in_shard(int index, int shard, int shards) { return index % shards == shard - 1; }

/// "3, 7, 12": the first `at_most` indices, then ", ..." (the missing or repeated items of a merge).
std::string format_indices(const std::vector<int>& indices, std::size_t at_most = 10);

}  // namespace ocplab::control
