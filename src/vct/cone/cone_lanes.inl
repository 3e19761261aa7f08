// The cone march in SIMD lanes (cone_batch.cpp), written once for any lane count. cone_batch.cpp
// includes this file once per instruction set, each time inside its own namespace and target
// region, after defining there `V`: the vector operations of that set (V::kLanes lanes; V::F
// floats, V::I 32-bit integers, V::M lane masks). It includes nothing itself.
//
// Why lanes per cone: a scalar lookup's time is a few hundred instructions in one chain from the
// sample's position, and most of them — the position, the clearance above the surface, log2 of
// the spacing, the opacity correction's power, the lit-side test, the compositing and the octree
// descent — are the same for every cone: the lanes' cones take them in one instruction stream.
// Only the brick sums stay per lane, in ConeSampler's AVX2 kernel (coneSampleFromBricks), which
// already packs a record's halves into a register; most lookups (60 % on Crytek Sponza) find no
// brick and skip them.

using F = V::F;
using I = V::I;
using M = V::M;
constexpr int kLanes = V::kLanes;

// The lanes' marches, one array per quantity so that a quantity of all lanes is one load.
struct alignas(64) LaneState {
    float ox[kLanes], oy[kLanes], oz[kLanes];  // origin
    float dx[kLanes], dy[kLanes], dz[kLanes];  // direction
    float sx[kLanes], sy[kLanes], sz[kLanes];  // the surface's point
    float nx[kLanes], ny[kLanes], nz[kLanes];  // and normal
    float t[kLanes], t0[kLanes], transmittance[kLanes];
    float radianceR[kLanes], radianceG[kLanes], radianceB[kLanes];
    float emissionR[kLanes], emissionG[kLanes], emissionB[kLanes];
    float occlusion[kLanes];
    int32_t last[kLanes];   // −1 (all bits) after the sample on the region's border
    int32_t query[kLanes];  // the cone a lane marches; −1: none (the batch is used up)
    int32_t samples[kLanes];
};

// One lookup per lane (ConeSample's fields), and where it was taken.
struct alignas(64) LaneSamples {
    float px[kLanes], py[kLanes], pz[kLanes];
    float opacity[kLanes], isoOpacity[kLanes];
    float normalX[kLanes], normalY[kLanes], normalZ[kLanes];
    float lightX[kLanes], lightY[kLanes], lightZ[kLanes];
    float radianceR[kLanes], radianceG[kLanes], radianceB[kLanes];
    float emissionR[kLanes], emissionG[kLanes], emissionB[kLanes];
};

// Gives `lane` the next cone of the batch that takes a sample (a cone whose jittered start lies
// beyond the maximum distance takes none: its result is empty, as traceCone's), or none.
void startLane(LaneState& s, int lane, std::span<const ConeQuery> queries, size_t& next, float maxDistance,
               std::span<ConeResult> results) {
    s.query[lane] = -1;
    while (next < queries.size()) {
        const size_t i = next++;
        const ConeQuery& q = queries[i];
        const float t0 = q.surface.start;
        if (!(t0 < maxDistance)) {
            results[i] = ConeResult{};
            continue;
        }
        s.ox[lane] = q.origin.x, s.oy[lane] = q.origin.y, s.oz[lane] = q.origin.z;
        s.dx[lane] = q.dir.x, s.dy[lane] = q.dir.y, s.dz[lane] = q.dir.z;
        s.sx[lane] = q.surface.point.x, s.sy[lane] = q.surface.point.y, s.sz[lane] = q.surface.point.z;
        s.nx[lane] = q.surface.normal.x, s.ny[lane] = q.surface.normal.y, s.nz[lane] = q.surface.normal.z;
        s.t[lane] = s.t0[lane] = t0;
        s.transmittance[lane] = 1.0f;
        s.radianceR[lane] = s.radianceG[lane] = s.radianceB[lane] = 0.0f;
        s.emissionR[lane] = s.emissionG[lane] = s.emissionB[lane] = 0.0f;
        s.occlusion[lane] = 0.0f;
        s.last[lane] = 0;
        s.samples[lane] = 0;
        s.query[lane] = int32_t(i);
        return;
    }
}

void finishLane(const LaneState& s, int lane, std::span<ConeResult> results) {
    ConeResult& r = results[size_t(s.query[lane])];
    r.radiance = vec3(s.radianceR[lane], s.radianceG[lane], s.radianceB[lane]);
    r.emission = vec3(s.emissionR[lane], s.emissionG[lane], s.emissionB[lane]);
    r.opacity = 1.0f - s.transmittance[lane];
    r.occlusion = s.occlusion[lane];
    r.samples = uint32_t(s.samples[lane]);
}

inline F splat(float v) {
    return V::splat(v);
}

// log2 of positive normal floats (the spacings, ≥ 1 cell; 1 − α ≥ 2⁻²⁴): the exponent plus
// 2·atanh(s)/ln 2 of the mantissa m ∈ [√½, √2), s = (m − 1)/(m + 1), |s| ≤ 0.172, to s¹¹ (the
// next term is below 10⁻¹¹). Exact for powers of two — whole spacings give whole levels, as
// log2f does — and within a few ulps of log2f elsewhere.
inline F log2Ps(F x) {
    const I bits = V::bitsOf(x);
    I exponent = V::subI(V::srli(bits, 23), V::splatI(127));
    F m = V::floatBits(V::orI(V::andI(bits, V::splatI(0x007FFFFF)), V::splatI(0x3F800000)));
    const M high = V::gt(m, splat(1.41421356f));
    m = V::select(high, m * splat(0.5f), m);
    exponent = V::subI(exponent, V::intOf(high));  // high = −1: one more
    const F s = (m - splat(1.0f)) / (m + splat(1.0f));
    const F s2 = s * s;
    F p = V::fmadd(s2, splat(1.0f / 11.0f), splat(1.0f / 9.0f));
    p = V::fmadd(s2, p, splat(1.0f / 7.0f));
    p = V::fmadd(s2, p, splat(1.0f / 5.0f));
    p = V::fmadd(s2, p, splat(1.0f / 3.0f));
    p = V::fmadd(s2, p, splat(1.0f));
    const F log2m = (s * p) * splat(2.0f / 0.693147180559945f);
    return V::toFloat(exponent) + log2m;
}

// 2^z for z ≤ 0: 2^round(z) by the exponent bits times 2^f, f ∈ [−½, ½], by its Taylor series to
// f⁷ (the next term is below 2·10⁻⁹); z below −126 is taken as −126 (a result under 2⁻¹²⁶, where
// powf's is as good as zero for the opacity it corrects).
inline F exp2Ps(F z) {
    z = V::max(z, splat(-126.0f));
    const F n = V::roundNearest(z);
    const F f = (z - n) * splat(0.693147180559945f);  // × ln 2: e^f
    F p = V::fmadd(f, splat(1.0f / 5040.0f), splat(1.0f / 720.0f));
    p = V::fmadd(f, p, splat(1.0f / 120.0f));
    p = V::fmadd(f, p, splat(1.0f / 24.0f));
    p = V::fmadd(f, p, splat(1.0f / 6.0f));
    p = V::fmadd(f, p, splat(0.5f));
    p = V::fmadd(f, p, splat(1.0f));
    p = V::fmadd(f, p, splat(1.0f));
    const I scale = V::slli(V::addI(V::toInt(n), V::splatI(127)), 23);
    return p * V::floatBits(scale);
}

// litSideVisibility (cone_trace.h) of the lanes' samples.
inline F litSideVisibilityPs(const LaneSamples& ls, F dx, F dy, F dz) {
    const F zero = splat(0.0f), one = splat(1.0f);
    const F iso = V::load(ls.isoOpacity);
    const F inv = one / iso;
    const F nx = V::load(ls.normalX) * inv;
    const F ny = V::load(ls.normalY) * inv;
    const F nz = V::load(ls.normalZ) * inv;
    const F lx = V::load(ls.lightX), ly = V::load(ls.lightY), lz = V::load(ls.lightZ);
    const F len = V::sqrt(V::fmadd(nz, nz, V::fmadd(ny, ny, nx * nx)));
    const F light2 = V::fmadd(lz, lz, V::fmadd(ly, ly, lx * lx));
    const F nDotLight = V::fmadd(nz, lz, V::fmadd(ny, ly, nx * lx));
    const F nDotDir = V::fmadd(nz, dz, V::fmadd(ny, dy, nx * dx));
    // The lit side's normal is ±n/len; the cone sees the face that points back along −dir.
    const F sign = V::select(V::lt(nDotLight, zero), splat(-1.0f), one);
    const F facing = (sign * (zero - nDotDir)) / len;
    const F t = V::min(V::max(V::fmadd(facing, splat(2.5f), splat(0.5f)), zero), one);
    const F v = (t * t) * V::fnmadd(splat(2.0f), t, splat(3.0f));
    const F seen = V::fmadd(v - one, V::min(len, one), one);
    const M sided = V::mand(V::mand(V::gt(iso, zero), V::ge(len, splat(1e-4f))), V::gt(light2, zero));
    return V::select(sided, seen, one);
}

// acc += value where mask (the lanes it leaves out keep acc, NaN or not in value).
inline void addMasked(float* acc, F value, M mask) {
    V::store(acc, V::load(acc) + V::keep(mask, value));
}

// The bricks of the nodes containing each sampling lane's leaf-grid cell on its levels l0 and
// l1 (l1 = l0 + 1 where the lookup blends two levels, else l0), kNull where there is none, for
// all lanes at once: each lane starts at depth min(l0, top.depth) with one gather from the top
// levels' table, then descends with one gather per level (at most leafLevel − top.depth + 1).
// The gathers are a chain of dependent loads: the table cuts it from up to 10 to up to 5.
// (ConeSampler instead re-uses each cone's last path; lanes taking turns in one scalar sampler
// would scramble its branches' history, which slows the lookups by more than the march's
// arithmetic saves.)
inline void descendLanes(const Octree& o, const TopNodes& top, I cx, I cy, I cz, I l0, I l1, M blended,
                         M sampling, I& brick0, I& brick1) {
    const int* nodes = reinterpret_cast<const int*>(o.nodes.data());  // svo::Node: children, brick
    const I none = V::splatI(-1), one = V::splatI(1);
    const I log2Resolution = V::splatI(o.leafLevel + 1);
    static_assert(TopNodes::kMaxDepth <= 6, "levelStarts holds levels 0..7");
    static constexpr int32_t levelStarts[8] = {int32_t(topLevelStart(0)), int32_t(topLevelStart(1)),
                                               int32_t(topLevelStart(2)), int32_t(topLevelStart(3)),
                                               int32_t(topLevelStart(4)), int32_t(topLevelStart(5)),
                                               int32_t(topLevelStart(6)), int32_t(topLevelStart(7))};
    brick0 = brick1 = none;
    I depth = V::minI(l0, V::splatI(top.depth));
    const I shift = V::subI(log2Resolution, depth);
    const I x = V::srlv(cx, shift), y = V::srlv(cy, shift), z = V::srlv(cz, shift);
    const I levelStart = V::lookup8(levelStarts, depth);
    const I index =
            V::addI(V::addI(levelStart, x), V::addI(V::sllv(y, depth), V::sllv(z, V::addI(depth, depth))));
    const I n0 = V::gather(reinterpret_cast<const int*>(top.nodes.data()), index, sampling);
    // n is each lane's node at `depth`.
    I n = n0;
    M alive = V::mandnot(V::eqI(n0, none), sampling);
    for (;;) {
        const M at0 = V::mand(alive, V::eqI(l0, depth));
        const M at1 = V::mand(V::mand(alive, blended), V::eqI(l1, depth));
        const M at = V::mor(at0, at1);
        if (V::any(at)) {
            const I brick = V::gather(nodes + 1, V::slli(n, 1), at);
            brick0 = V::selectI(at0, brick, brick0);
            brick1 = V::selectI(at1, brick, brick1);
        }
        alive = V::mand(alive, V::gtI(l1, depth));
        if (!V::any(alive)) return;
        const I children = V::gather(nodes, V::slli(n, 1), alive);
        alive = V::mandnot(V::eqI(children, none), alive);
        const I bit = V::subI(V::subI(log2Resolution, one), depth);
        const I bx = V::andI(V::srlv(cx, bit), one);
        const I by = V::andI(V::srlv(cy, bit), one);
        const I bz = V::andI(V::srlv(cz, bit), one);
        const I child = V::orI(bx, V::orI(V::slli(by, 1), V::slli(bz, 2)));
        n = V::selectI(alive, V::addI(children, child), n);
        depth = V::addI(depth, one);
    }
}

// A march step's first half (positions, levels, the descent) leaves in Step what its second half
// (the brick sums, the compositing, the lanes' ends) needs.
struct alignas(64) Step {
    float spacing[kLanes], step[kLanes], share[kLanes];
    int32_t level0[kLanes], brick0[kLanes], brick1[kLanes];
    int32_t cellX[kLanes], cellY[kLanes], cellZ[kLanes];
    M sampling, last;
};

// Lanes of one group. Two groups take turns: one group's descent (a chain of dependent gathers)
// runs while the other's brick sums do, so that each hides the other's latency.
struct LaneGroup {
    LaneState s{};
    LaneSamples ls{};
    Step step{};
};

struct Batch {
    const Octree& o;
    const TopNodes& top;
    std::span<const ConeQuery> queries;
    std::span<ConeResult> results;
    float tanHalfAngle;
    const ConeOptions& options;
    float maxDistance;
    size_t next = 0;  // the first query no lane has taken
};

inline M activeLanes(const LaneState& s) {
    return V::gtI(V::loadI(s.query), V::splatI(-1));
}

// The first half of a step of every lane of the group with a cone; false: the group has none.
bool marchAndDescend(const Batch& b, LaneGroup& g) {
    const Octree& o = b.o;
    LaneState& s = g.s;
    LaneSamples& ls = g.ls;
    Step& st = g.step;
    const M active = activeLanes(s);
    if (!V::any(active)) return false;
    const F zero = splat(0.0f), one = splat(1.0f);
    const F region = splat(float(o.grid.resolution)), leaf = splat(float(o.leafLevel));
    const F t = V::load(s.t);
    const F dx = V::load(s.dx), dy = V::load(s.dy), dz = V::load(s.dz);
    const F diameter = V::max(one, (t + t) * splat(b.tanHalfAngle));
    F px = V::fmadd(t, dx, V::load(s.ox));
    F py = V::fmadd(t, dy, V::load(s.oy));
    F pz = V::fmadd(t, dz, V::load(s.oz));
    const F height =
            V::fmadd(pz - V::load(s.sz), V::load(s.nz),
                     V::fmadd(py - V::load(s.sy), V::load(s.ny), (px - V::load(s.sx)) * V::load(s.nx)));
    const F spacing =
            V::min(V::max((height - splat(kConeSurfaceReach)) / splat(kConeClearance), one), diameter);
    // Inside the region (the ordered compares are false for NaN).
    const M inside = V::mand(V::mand(V::mand(V::ge(px, zero), V::ge(py, zero)), V::ge(pz, zero)),
                             V::mand(V::mand(V::le(px, region), V::le(py, region)), V::le(pz, region)));
    const M outside = V::mandnot(inside, active);
    // As traceCone: a first sample outside, or a non-finite one, ends the cone; a later one is
    // clamped onto the border and is the cone's last.
    const M finite = V::lt(V::abs(px + py + pz), splat(INFINITY));
    const M endsMask = V::mand(outside, V::mor(V::eq(t, V::load(s.t0)), V::mnot(finite)));
    const M clamped = V::mandnot(endsMask, outside);
    px = V::select(clamped, V::min(V::max(px, zero), region), px);
    py = V::select(clamped, V::min(V::max(py, zero), region), py);
    pz = V::select(clamped, V::min(V::max(pz, zero), region), pz);
    const M last = V::mor(V::maskOf(V::loadI(s.last)), clamped);
    const M sampling = V::mandnot(endsMask, active);
    const F level = V::max(zero, leaf - log2Ps(spacing));
    const F step = splat(b.options.stepFactor) * diameter;
    // The lookups: levelPair (sample.cpp) and the descent for all lanes, then the brick sums
    // of the lanes that found a brick.
    const F clampedLevel = V::min(V::max(level, zero), leaf);  // max: NaN → 0
    const F floorLevel = V::floor(clampedLevel);
    const M blended = V::mand(V::gt(clampedLevel, floorLevel), V::lt(floorLevel, leaf));
    const F share = V::keep(blended, clampedLevel - floorLevel);
    const I l0 = V::toInt(floorLevel);
    const I l1 = V::subI(l0, V::intOf(blended));  // blended = −1
    const I resolutionLess1 = V::splatI(o.grid.resolution - 1);
    const I cx = V::minI(V::truncInt(px), resolutionLess1);
    const I cy = V::minI(V::truncInt(py), resolutionLess1);
    const I cz = V::minI(V::truncInt(pz), resolutionLess1);
    I brick0, brick1;
    descendLanes(o, b.top, cx, cy, cz, l0, l1, blended, sampling, brick0, brick1);
    V::storeI(st.level0, l0);
    V::storeI(st.brick0, brick0);
    V::storeI(st.brick1, brick1);
    V::storeI(st.cellX, cx);
    V::storeI(st.cellY, cy);
    V::storeI(st.cellZ, cz);
    V::store(st.share, share);
    V::store(ls.px, px);
    V::store(ls.py, py);
    V::store(ls.pz, pz);
    V::store(ls.opacity, zero);
    V::store(st.spacing, spacing);
    V::store(st.step, step);
    st.sampling = sampling;
    st.last = last;
    return true;
}

// The second half: the brick sums of the lanes that found a brick, the compositing, and the next
// cone for each lane whose cone ended.
void sumAndComposite(Batch& b, LaneGroup& g) {
    const Octree& o = b.o;
    LaneState& s = g.s;
    LaneSamples& ls = g.ls;
    const Step& st = g.step;
    const F zero = splat(0.0f), one = splat(1.0f);
    const M active = activeLanes(s);
    const M sampling = st.sampling;
    const I none = V::splatI(-1);
    const M found = V::mandnot(V::mand(V::eqI(V::loadI(st.brick0), none), V::eqI(V::loadI(st.brick1), none)),
                               sampling);
    V::storeI(s.samples, V::subI(V::loadI(s.samples), V::intOf(sampling)));
    for (unsigned mask = V::bits(found); mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(mask);
        const vec3 dir(s.dx[lane], s.dy[lane], s.dz[lane]);
        const ConeSample c = coneSampleFromBricks(
                o, vec3(ls.px[lane], ls.py[lane], ls.pz[lane]),
                ivec3(st.cellX[lane], st.cellY[lane], st.cellZ[lane]), st.level0[lane], st.share[lane],
                uint32_t(st.brick0[lane]), uint32_t(st.brick1[lane]), b.options.anisotropic ? &dir : nullptr);
        ls.opacity[lane] = c.opacity, ls.isoOpacity[lane] = c.isoOpacity;
        ls.normalX[lane] = c.normal.x, ls.normalY[lane] = c.normal.y, ls.normalZ[lane] = c.normal.z;
        ls.lightX[lane] = c.lightDir.x, ls.lightY[lane] = c.lightDir.y, ls.lightZ[lane] = c.lightDir.z;
        ls.radianceR[lane] = c.radiance.x, ls.radianceG[lane] = c.radiance.y,
        ls.radianceB[lane] = c.radiance.z;
        ls.emissionR[lane] = c.emission.x, ls.emissionG[lane] = c.emission.y,
        ls.emissionB[lane] = c.emission.z;
    }

    // Composite (traceCone's): opacity per spacing of its level, corrected for the step.
    const F t = V::load(s.t);
    const F dx = V::load(s.dx), dy = V::load(s.dy), dz = V::load(s.dz);
    const F spacing = V::load(st.spacing), step = V::load(st.step);
    const M last = st.last;
    const F opacity = V::load(ls.opacity);
    const M seen = V::mand(sampling, V::gt(opacity, splat(1e-6f)));
    if (V::any(seen)) {
        const F clear = one - V::min(opacity, one);  // 1 − α
        const F ratio = step / spacing;
        const F power = V::keep(V::gt(clear, zero), exp2Ps(ratio * log2Ps(clear)));
        const F corrected = one - V::select(V::eq(ratio, splat(0.5f)), V::sqrt(clear), power);
        const F transmittance = V::load(s.transmittance);
        const F attenuated = transmittance * corrected;
        const F weight = attenuated / opacity;  // un-premultiplies
        const F lit = weight * litSideVisibilityPs(ls, dx, dy, dz);
        addMasked(s.radianceR, lit * V::load(ls.radianceR), seen);
        addMasked(s.radianceG, lit * V::load(ls.radianceG), seen);
        addMasked(s.radianceB, lit * V::load(ls.radianceB), seen);
        addMasked(s.emissionR, weight * V::load(ls.emissionR), seen);
        addMasked(s.emissionG, weight * V::load(ls.emissionG), seen);
        addMasked(s.emissionB, weight * V::load(ls.emissionB), seen);
        addMasked(s.occlusion, attenuated / V::fmadd(splat(b.options.aoFalloff), t, one), seen);
        V::store(s.transmittance, V::select(seen, transmittance * (one - corrected), transmittance));
    }
    const F advanced = V::select(sampling, t + step, t);
    V::store(s.t, advanced);
    V::storeI(s.last, V::intOf(last));
    // The loop condition of traceCone: t < maximum distance, transmittance > 0.01, not last.
    const M goesOn = V::mandnot(last, V::mand(V::lt(advanced, splat(b.maxDistance)),
                                              V::gt(V::load(s.transmittance), splat(0.01f))));
    const M done = V::mandnot(V::mand(goesOn, sampling), active);
    for (unsigned mask = V::bits(done); mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(mask);
        finishLane(s, lane, b.results);
        startLane(s, lane, b.queries, b.next, b.maxDistance, b.results);
    }
}

void traceConesLanes(const Octree& o, const TopNodes& top, std::span<const ConeQuery> queries,
                     float tanHalfAngle, const ConeOptions& options, std::span<ConeResult> results) {
    Batch batch{o, top, queries, results, tanHalfAngle, options, coneMaxDistance(o, options)};
    constexpr int kGroups = 2;
    LaneGroup groups[kGroups];
    for (LaneGroup& g : groups)
        for (int lane = 0; lane < kLanes; ++lane)
            startLane(g.s, lane, queries, batch.next, batch.maxDistance, results);
    bool live[kGroups];
    for (;;) {
        bool any = false;
        for (int k = 0; k < kGroups; ++k) any |= live[k] = marchAndDescend(batch, groups[k]);
        if (!any) return;
        for (int k = 0; k < kGroups; ++k)
            if (live[k]) sumAndComposite(batch, groups[k]);
    }
}
