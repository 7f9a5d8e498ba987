// ConstrainedAmdOrdering: a fill-reducing elimination order for a small
// symmetric variable graph in which chosen variables must come last.
//
// The incremental smoother (incremental_smoother.h) reorders only the top of
// its Bayes tree at each update. Putting the variables of the newest factors
// last keeps them near the root, so the next update, which most likely touches
// them again, re-eliminates few cliques (iSAM2's constrained ordering; Kaess et
// al. 2012, section 5). Approximate minimum degree (Eigen's AMD) orders the
// whole graph; the constrained variables are then moved, in AMD's relative
// order, behind the others. That can add fill where CCOLAMD would not, but the
// constrained set is a handful of variables.
//
// Pure function; thread-compatible.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_ELIMINATION_ORDERING_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_ELIMINATION_ORDERING_H_

#include <utility>
#include <vector>

namespace loopmap {

// Variables are 0 .. num_variables - 1; `adjacency` lists undirected pairs
// (duplicates and either orientation allowed). `last` is empty (no constraint)
// or num_variables long. Returns each variable once, in elimination order,
// with every variable whose `last` is true after every one whose `last` is
// false.
std::vector<int> ConstrainedAmdOrdering(int num_variables,
                                        const std::vector<std::pair<int, int>>& adjacency,
                                        const std::vector<bool>& last);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_ELIMINATION_ORDERING_H_
