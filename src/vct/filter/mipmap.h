// Pre-filtering of the octree (paper §4.2, "mipmapping"): inner bricks from their children,
// bottom-up level by level.
//
// Isotropic: a parent sample is the 3×3×3 tent filter of the child-level corner lattice around it
// (weights 1/8 centre, 1/16 face, 1/32 edge, 1/64 corner), applied to premultiplied values, so
// empty space counts as zero and the mean is conserved.
//
// Anisotropic (the same plus, per sample, 6 directional values): for direction +X, the three
// child-lattice layers x = −1, 0, +1 around the sample, each tent-filtered across (y, z) with the
// 2D weights 1/4 centre, 1/8 edge, 1/16 corner, composited front to back along +X (from −1 to
// +1). The outer layers are half a child spacing thick, the middle one a whole spacing, so layer
// opacities are corrected to their thickness, α' = 1 − (1 − α)^t, and the result is the opacity
// across one parent sample spacing along the direction. Colour-like values follow the corrected
// opacities. Children on the leaf level have no directions: their isotropic values are used.
// See docs/octree.md for the derivation and the expected values of the tests.
#pragma once

#include "vct/octree/octree.h"

namespace vct {

/// What a filter pass writes. Light: radiance and light direction only (after light injection
/// or a bounce), reading the opacities that the directional compositing needs; the geometry
/// (opacity, colour, normal, emission) is left as it is. Geometry: the geometry only, the light
/// left as it is — a new octree's, which has no light yet (its light records are not touched).
/// All: both. A pass that writes the light keeps BrickPool::lit, and a light pass leaves the
/// bricks whose children are all dark as they are where they hold zeros already.
enum class FilterAttributes { All, Geometry, Light };

/// Filters every inner level from the level below, bottom-up.
void filterOctree(Octree& octree, FilterAttributes what = FilterAttributes::All);

/// Re-filters only the inner nodes that depend on changed nodes, bottom-up. `changed` has one
/// flag per node (octree.nodes.size()); the caller flags the leaves whose bricks it rewrote (for
/// example writeLeafRadiance with the previous light). A node is re-filtered when a child of its
/// 27-neighbourhood is flagged (the tent reaches one child spacing into the neighbours), or when
/// the caller flagged it, and is flagged in turn. Gives the same bits as filterOctree over the whole tree
/// (the same sums in the same order). Returns the number of inner nodes re-filtered.

uint32_t refilterChanged(Octree& octree, std::vector<uint8_t>& changed,
                         FilterAttributes what = FilterAttributes::All);

/// Filters one inner level from the level below; `hood` is levelNeighborhood() of `level`.
/// With `changed` (flags per node), only the flagged nodes of the level.
void filterLevel(Octree& octree, int level, const LevelNeighborhood& hood,
                 FilterAttributes what = FilterAttributes::All,
                 const std::vector<uint8_t>* changed = nullptr);

}  // namespace vct
