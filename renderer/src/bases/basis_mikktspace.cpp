// MikkTSpace, written from the published algorithm: Morten S. Mikkelsen, "Simulation of Wrinkled
// Surfaces Revisited" (2008), and the behaviour documented in the reference implementation
// (mikktspace.h): vertices welded by value, per-triangle first-order derivatives with their
// magnitudes and an orientation flag, vertex groups grown over shared edges among triangles of
// one orientation, derivatives projected onto each vertex's normal plane and weighted by the
// corner angle. The output matches the reference per corner; results do not depend on how the
// input is indexed, because vertices are welded by value first (they depend, as the reference's
// do, on the order of the triangles). That includes the reference's one quirk in pairing shared
// edges: it never sorts the last run of its sorted edges, so shared edges at the vertex it
// numbers last pair only where its quicksort left their halves side by side; that order is
// reproduced where it matters (pair_last_run; README, "Texture-space bases";
// tests/renderer/mikktspace_regression_test.cpp).
//
// Texture coordinates enter as (s, t) = (u, 1 - v): MikkTSpace's orientation flag is then +1
// exactly for glTF's standard mapping. Normals enter exactly as given, as the reference takes
// them: it projects with v - (n . v) n whether or not n is unit.

#include "bases/basis_internal.hpp"
#include "bases/huge_buffer.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <optional>
#include <span>
#include <unordered_map>
#include <utility>

namespace dot3::basis_detail {

namespace {

inline bool not_zero(float f) {
    return std::fabs(f) > FLT_MIN;
}
inline bool not_zero(Vec3 v) {
    return not_zero(v.x) || not_zero(v.y) || not_zero(v.z);
}
inline Vec3 normalized_if_nonzero(Vec3 v) {
    return not_zero(v) ? (1.0f / length(v)) * v : v;
}

// The scratch arrays every element of which is written before it is read: HugeVector's memory,
// left as the allocator gives it instead of zeroed first.
template <typename T> struct ScratchAllocator : HugeAllocator<T> {
    ScratchAllocator() = default;
    template <typename U> ScratchAllocator(const ScratchAllocator<U> &) noexcept {}
    template <typename U> void construct(U *p) noexcept {
        ::new (static_cast<void *>(p)) U; // default-initialized: indeterminate until written
    }
    template <typename U, typename... Args> void construct(U *p, Args &&...args) {
        ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
    }
};
template <typename T> using ScratchVector = std::vector<T, ScratchAllocator<T>>;

// Triangle flags.
constexpr std::uint8_t kOrientPreserving = 1; // UV determinant > 0
constexpr std::uint8_t kGroupWithAny = 2;     // zero UV area (or zero derivative): joins any group
constexpr std::uint8_t kGrouped = 4;          // << corner: the corner is in a group (bits 2 to 4)
constexpr std::uint8_t kAnyGrouped = kGrouped * 7;
constexpr std::uint8_t kDegenerate = 32; // two corners on one welded vertex or one position
// A neighbour slot the reference leaves empty although a matching edge exists (its last run).
constexpr int kUnpaired = -2;

// The normals MikkTSpace works with: the caller's as given (the reference neither normalizes
// them nor replaces a zero one), or the flat ones made for a mesh without normals.
const float *working_normals(const Prepared &m) {
    return m.given_normals.empty() ? m.normals.data() : m.given_normals.data();
}

// Welds vertices by exact value of position, normal as given and (s, t) = (u, 1 - v), as the
// reference does: its output is the same however the mesh was indexed, and two v that round to
// one t are one vertex to it. Returns, per input vertex, its representative.
ScratchVector<std::uint32_t> weld(const Prepared &m) {
    const std::size_t n = m.vertex_count();
    struct Key {
        float f[8];
    };
    const float *normals = working_normals(m);
    const auto key_of = [&](std::size_t v) {
        Key k;
        std::memcpy(k.f, &m.positions[v * 3], 12);
        std::memcpy(k.f + 3, &normals[v * 3], 12);
        k.f[6] = m.uvs[v * 2];
        k.f[7] = 1.0f - m.uvs[v * 2 + 1];
        for (float &x : k.f) {
            x += 0.0f; // -0 and +0 compare equal in the reference: give them the same bits
        }
        return k;
    };
    // Open addressing over vertex ids, sized to a power of two at least twice n.
    std::size_t cap = 16;
    while (cap < n * 2) {
        cap <<= 1;
    }
    HugeVector<std::uint32_t> table(cap, UINT32_MAX);
    ScratchVector<Key> keys(n);
    ScratchVector<std::uint32_t> rep(n);
    for (std::size_t v = 0; v < n; ++v) {
        keys[v] = key_of(v);
        std::uint64_t h = 1469598103934665603ull;
        for (float x : keys[v].f) {
            std::uint32_t bits;
            std::memcpy(&bits, &x, 4);
            h = (h ^ bits) * 1099511628211ull;
        }
        h ^= h >> 29;
        std::size_t slot = std::size_t(h) & (cap - 1);
        for (;;) {
            const std::uint32_t other = table[slot];
            if (other == UINT32_MAX) {
                table[slot] = std::uint32_t(v);
                rep[v] = std::uint32_t(v);
                break;
            }
            // Bitwise on purpose: the weld joins corners whose attributes are the same bits, as
            // the hash above does (-0 and +0 stay apart, as they do in the reference).
            // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison)
            if (std::memcmp(keys[other].f, keys[v].f, sizeof(Key)) == 0) {
                rep[v] = other;
                break;
            }
            slot = (slot + 1) & (cap - 1);
        }
    }
    return rep;
}

// ---- The reference's numbering and edge order --------------------------------------------------
//
// The reference finds shared edges by sorting all edges (lower vertex, upper vertex, face) and
// pairing neighbours in sorted order, but its sort leaves the last run of equal lower vertices (the
// edges at the vertex it numbers last) in the order its quicksort on the lower vertex left them:
// neither sorted on the upper vertex nor on the face. A shared edge there pairs only when its two
// halves happen to be next to each other. Matching it needs the reference's vertex numbers (its
// weld keeps, for each welded vertex, the corner that comes first in its spatial partition's
// order; the number is that corner's face * 4 + corner) and the order of its quicksort, both
// reproduced here from the reference's algorithm (mikktspace.c: GenerateSharedVerticesIndexList,
// MergeVertsFast, QuickSortEdges, BuildNeighborsFast).

// The reference's number for corner k of the input (face k / 3, corner k % 3).
inline std::uint32_t reference_code(std::size_t k) {
    return std::uint32_t((k / 3) << 2 | (k % 3));
}

constexpr std::uint32_t kNoCode = UINT32_MAX;
constexpr std::size_t kReferenceCells = 2048; // the reference's grid along the longest axis

// The reference's weld numbering: for each welded vertex (dot3's weld class, which is the
// reference's: equal position, normal and (s, t)), the number of the corner the reference keeps.
class ReferenceWeld {
  public:
    ReferenceWeld(const float *positions, std::span<const std::uint32_t> indices,
                  const ScratchVector<std::uint32_t> &rep, Vec3 lo, Vec3 hi)
        : positions_(positions), indices_(indices), rep_(rep), number_(rep.size(), kNoCode),
          corners_of_(rep.size(), 0) {
        // The grid's axis: the bounding box's longest, x on ties, as the reference chooses.
        const Vec3 d = hi - lo;
        axis_ = d.y > d.x && d.y > d.z ? 1 : d.z > d.x ? 2 : 0;
        lo_ = axis_ == 0 ? lo.x : axis_ == 1 ? lo.y : lo.z;
        hi_ = axis_ == 0 ? hi.x : axis_ == 1 ? hi.y : hi.z;
    }

    /// The reference's grid cell of a coordinate on the grid's axis (FindGridCell).
    std::size_t cell_of(float x) const {
        const float f = float(kReferenceCells) * ((x - lo_) / (hi_ - lo_));
        if (!(f >= 0)) {
            return 0; // negative, or NaN (which the reference's cast makes 0)
        }
        return f < float(kReferenceCells) ? std::size_t(f) : kReferenceCells - 1;
    }
    std::size_t cell_of_vertex(std::uint32_t v) const { return cell_of(positions_[v * 3 + axis_]); }

    /// Numbers the welded vertices of the given cells (each listed once).
    void number_cells(const std::vector<std::size_t> &cells) {
        std::vector<std::uint8_t> wanted(kReferenceCells, 0);
        for (std::size_t c : cells) {
            wanted[c] = 1;
        }
        // Only coordinates near the wanted cells need their cell computed: cells are monotonic
        // in the coordinate, and a cell spans (hi - lo) / 2048.
        const float width = (hi_ - lo_) / float(kReferenceCells);
        float from = hi_, to = lo_;
        for (std::size_t c : cells) {
            from = std::min(from, lo_ + (float(c) - 2) * width);
            to = std::max(to, lo_ + (float(c) + 3) * width);
        }
        const bool filter = std::isfinite(width) && width > 0;
        // The vertices in the wanted cells, then their corners (in order), without reading a
        // position for each corner.
        HugeVector<std::uint8_t> in_cell(rep_.size());
        for (std::size_t v = 0; v < in_cell.size(); ++v) {
            const float x = positions_[v * 3 + std::size_t(axis_)];
            in_cell[v] = std::uint8_t((!filter || (x >= from && x <= to)) && wanted[cell_of(x)]);
        }
        std::vector<std::vector<std::uint32_t>> table(kReferenceCells);
        for (std::size_t k = 0; k < indices_.size(); ++k) {
            const std::uint32_t v = indices_[k];
            if (in_cell[v]) {
                table[cell_of_vertex(v)].push_back(std::uint32_t(k));
            }
        }
        for (std::size_t c : cells) {
            load(table[c].data(), table[c].size());
            merge();
        }
    }
    /// Sorts the corners by cell (once), so that vertices can be numbered one at a time
    /// (number_lazily).
    void index_cells() {
        if (!cell_start_.empty()) {
            return;
        }
        ScratchVector<std::uint32_t> vertex_cell(rep_.size());
        for (std::size_t v = 0; v < vertex_cell.size(); ++v) {
            vertex_cell[v] = std::uint32_t(cell_of_vertex(std::uint32_t(v)));
        }
        cell_start_.assign(kReferenceCells + 1, 0);
        for (const std::uint32_t v : indices_) {
            ++cell_start_[vertex_cell[v] + 1];
        }
        for (std::size_t c = 0; c < kReferenceCells; ++c) {
            cell_start_[c + 1] += cell_start_[c];
        }
        cell_order_.resize(indices_.size());
        std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (std::size_t k = 0; k < indices_.size(); ++k) {
            cell_order_[fill[vertex_cell[indices_[k]]]++] = std::uint32_t(k);
        }
        // Each cell's corners are loaded in place when one of its vertices is first asked for.
        corners_.resize(indices_.size());
        code_.resize(indices_.size());
        welded_.resize(indices_.size());
        cell_root_.assign(kReferenceCells, -1);
    }
    /// Numbers every welded vertex (index_cells must have run).
    void number_all() {
        for (const std::uint32_t v : indices_) {
            number_lazily(rep_[v]);
        }
    }
    /// The number of a welded vertex (dot3's class representative): the parts of its cell that
    /// hold its corners are split as the reference splits them, the first time it is asked for
    /// (index_cells must have run). The other parts of the cell wait until one of their vertices
    /// is asked for: a part's split does not depend on the parts beside it.
    std::uint32_t number_lazily(std::uint32_t rep_vertex) {
        if (number_[rep_vertex] == kNoCode) {
            number_by_descent(rep_vertex);
        }
        return number_[rep_vertex];
    }
    /// The number of a welded vertex (dot3's class representative) once its cell is numbered.
    std::uint32_t number(std::uint32_t rep_vertex) const { return number_[rep_vertex]; }

  private:
    // A loaded corner: its position and its slot in the loaded cell (code_, welded_), in 16 bytes,
    // so that a swap moves one vector and the bounds take one vector minimum and maximum (the
    // fourth lane, the slot's bits, is carried along and never read).
    struct alignas(16) Corner {
        float p[3];
        std::uint32_t slot;
    };
    using Lanes = float __attribute__((vector_size(16)));
    static Lanes lanes(const Corner &c) {
        Lanes v;
        std::memcpy(&v, &c, sizeof v);
        return v;
    }
    // Bounds of some corners: per lane the least and the greatest, as std::min and std::max (and
    // the reference's comparisons) keep them.
    struct Bounds {
        static constexpr float kInf = std::numeric_limits<float>::infinity();
        Lanes mn = {kInf, kInf, kInf, kInf};
        Lanes mx = {-kInf, -kInf, -kInf, -kInf};
        void add(Lanes v) {
            mn = v < mn ? v : mn;
            mx = mx < v ? v : mx;
        }
    };
    struct Part {
        int left, right;
        Bounds bounds;
    };

    // One cell's corners, in the reference's order (ascending), and how many of them each welded
    // vertex has.
    void load(const std::uint32_t *corners, std::size_t count) {
        corners_.resize(count);
        code_.resize(count);
        welded_.resize(count);
        for (std::size_t i = 0; i < count; ++i) {
            const std::uint32_t v = indices_[corners[i]];
            const float *p = positions_ + std::size_t(v) * 3;
            corners_[i] = {{p[0], p[1], p[2]}, std::uint32_t(i)};
            code_[i] = reference_code(corners[i]);
            welded_[i] = rep_[v];
            ++corners_of_[rep_[v]];
        }
    }
    void keep(std::size_t i) {
        const std::uint32_t slot = corners_[i].slot;
        std::uint32_t &n = number_[welded_[slot]];
        n = n == kNoCode ? code_[slot] : n;
    }

    // MergeVertsFast on the loaded cell: splits its corners at the middle of their bounding box's
    // longest axis (the reference's in-place partition, whose order decides which corner comes
    // first) until a part cannot be split; there the first corner of each welded vertex is the
    // one kept. A welded vertex's corners share a position, so they end in one part, and a part
    // holding only one welded vertex's corners (a corner alone, say) keeps its first corner: the
    // reference splits it no further. The reference takes a part's bounds in a pass of its own;
    // here each side's bounds are gathered as the partition sorts a corner to it (the same bounds:
    // the least and greatest of finite values do not depend on the order they come in).
    void merge() {
        const int count = int(corners_.size());
        parts_.clear();
        if (count > 0) {
            parts_.push_back(part_of(0, count - 1));
        }
        while (!parts_.empty()) {
            const Part part = parts_.back();
            parts_.pop_back();
            Split sides;
            if (split(part, sides)) {
                if (sides.below.left <= sides.below.right) {
                    parts_.push_back(sides.below);
                }
                if (sides.above.left <= sides.above.right) {
                    parts_.push_back(sides.above);
                }
            }
        }
        for (std::size_t i = 0; i < corners_.size(); ++i) {
            corners_of_[welded_[i]] = 0;
        }
    }
    // The corners [left, right] with their bounds.
    Part part_of(int left, int right) const {
        Part part{left, right, {}};
        for (int l = left; l <= right; ++l) {
            part.bounds.add(lanes(corners_[std::size_t(l)]));
        }
        return part;
    }
    // How a part was split: the channel and the middle, and its sides (either may be empty).
    struct Split {
        std::size_t ch = 0;
        float sep = 0;
        Part below, above;
    };
    // One step of MergeVertsFast on a part: false when the part is not split further (its
    // corners' welded vertices are then numbered), else its sides.
    bool split(const Part &part, Split &out) {
        Corner *const cs = corners_.data();
        const int left = part.left, right = part.right;
        if (left > right) {
            return false;
        }
        if (std::uint32_t(right - left + 1) == corners_of_[welded_[cs[left].slot]]) {
            keep(std::size_t(left));
            return false;
        }
        const Lanes mn = part.bounds.mn, mx = part.bounds.mx;
        const float dx = mx[0] - mn[0], dy = mx[1] - mn[1], dz = mx[2] - mn[2];
        const std::size_t ch = dy > dx && dy > dz ? 1 : dz > dx ? 2 : 0;
        const float sep = 0.5f * (mx[ch] + mn[ch]);
        // A part that cannot be split: its middle is not strictly inside its bounds. Written so
        // that a NaN middle (infinite positions of both signs) ends the split too, as the
        // reference's isfinite check does; any other split leaves each side smaller.
        if (!(sep < mx[ch] && sep > mn[ch])) {
            for (int l = left; l <= right; ++l) {
                keep(std::size_t(l));
            }
            return false;
        }
        Bounds below, above; // of the corners sorted left (< sep) and right
        int il = left, ir = right;
        while (il < ir) {
            while (il < ir && cs[il].p[ch] < sep) {
                below.add(lanes(cs[il]));
                ++il;
            }
            while (il < ir && !(cs[ir].p[ch] < sep)) {
                above.add(lanes(cs[ir]));
                --ir;
            }
            if (il < ir) {
                std::swap(cs[il], cs[ir]);
                below.add(lanes(cs[il]));
                above.add(lanes(cs[ir]));
                ++il;
                --ir;
            }
        }
        if (il == ir) {
            if (cs[ir].p[ch] < sep) {
                below.add(lanes(cs[il]));
                ++il;
            } else {
                above.add(lanes(cs[ir]));
                --ir;
            }
        }
        out.ch = ch;
        out.sep = sep;
        out.below = {left, ir, below};
        out.above = {il, right, above};
        return true;
    }

    // The lazy numbering's record of the reference's partition of each cell: a part, and once it
    // is split, where its sides are (`below`, and `below` + 1 above).
    struct Node {
        Part part;
        std::size_t ch = 0;
        float sep = 0;
        int below = kPending;
    };
    static constexpr int kPending = -1; // not split yet
    static constexpr int kLeaf = -2;    // not split further: its vertices numbered

    // Numbers `v` by splitting only the parts that hold its corners, from its cell's whole.
    void number_by_descent(std::uint32_t v) {
        const std::size_t c = cell_of_vertex(v);
        if (cell_root_[c] < 0) {
            const std::uint32_t begin = cell_start_[c], end = cell_start_[c + 1];
            for (std::uint32_t i = begin; i < end; ++i) {
                const std::uint32_t w = indices_[cell_order_[i]];
                const float *p = positions_ + std::size_t(w) * 3;
                corners_[i] = {{p[0], p[1], p[2]}, i};
                code_[i] = reference_code(cell_order_[i]);
                welded_[i] = rep_[w];
                ++corners_of_[rep_[w]];
            }
            cell_root_[c] = int(nodes_.size());
            nodes_.push_back({part_of(int(begin), int(end) - 1)});
        }
        const float *p = positions_ + std::size_t(v) * 3;
        for (int i = cell_root_[c]; number_[v] == kNoCode;) {
            if (nodes_[std::size_t(i)].below == kPending) {
                Split sides;
                if (!split(nodes_[std::size_t(i)].part, sides)) {
                    nodes_[std::size_t(i)].below = kLeaf;
                    break;
                }
                Node &node = nodes_[std::size_t(i)];
                node.ch = sides.ch;
                node.sep = sides.sep;
                node.below = int(nodes_.size());
                nodes_.push_back({sides.below});
                nodes_.push_back({sides.above});
            }
            const Node &node = nodes_[std::size_t(i)];
            if (node.below == kLeaf) {
                break;
            }
            i = node.below + (p[node.ch] < node.sep ? 0 : 1);
        }
    }

    const float *positions_;
    std::span<const std::uint32_t> indices_;
    const ScratchVector<std::uint32_t> &rep_;
    HugeVector<std::uint32_t> number_;     // by dot3's representative vertex
    HugeVector<std::uint32_t> corners_of_; // by it: its corners in the loaded cell
    ScratchVector<Corner> corners_;        // the loaded cell's (index_cells: every cell's)
    ScratchVector<std::uint32_t> code_;    // by slot: the corner's reference number
    ScratchVector<std::uint32_t> welded_;  // by slot: its welded vertex
    std::vector<Part> parts_;
    // index_cells(): the corners in cell order, each cell's start, and its partition's root in
    // nodes_ (-1 until its corners are loaded).
    ScratchVector<std::uint32_t> cell_order_;
    std::vector<std::uint32_t> cell_start_;
    std::vector<int> cell_root_;
    std::vector<Node> nodes_;
    int axis_ = 0;
    float lo_ = 0, hi_ = 0;
};

// An edge as the reference sorts it on its lower end's number: the range that number lies in
// (lo == hi once it is known exactly) and dot3's index of the edge (face * 3 + corner). A welded
// vertex's number is one of its corners' numbers, so it lies between its first and its last; most
// of the sort's comparisons are decided by those bounds alone, and only the edges whose range
// holds a pivot need their ends numbered (their cells of the reference's weld partitioned).
struct RefEdge {
    std::uint32_t lo, hi, edge;
};

// The reference's quicksort of its edges on the lower end (QuickSortEdges, channel 0), as far as it
// decides where the edges with the highest lower end, `top`, go: each part is split as the
// reference splits it (the pivot drawn from a seed that each split passes on to its parts), but
// only parts holding such edges are split further. They end as the array's last edges, in the
// reference's order. `exact(e)` makes an edge's range its number (lo = hi); a comparison the
// ranges decide is the one the numbers would give.
template <class Exact>
void reference_quicksort_top(RefEdge *edges, int count, std::uint32_t seed, std::uint32_t top,
                             const Exact &exact) {
    struct Part {
        int left, right;
        std::uint32_t seed;
    };
    const auto is_top = [&](RefEdge &e) {
        if (e.lo > top || e.hi < top) {
            return false;
        }
        exact(e);
        return e.lo == top;
    };
    const auto holds_top = [&](int left, int right) {
        for (int i = left; i <= right; ++i) {
            if (is_top(edges[i])) {
                return true;
            }
        }
        return false;
    };
    const auto less = [&](RefEdge &e, std::uint32_t mid) {
        if (e.hi < mid || e.lo >= mid) {
            return e.hi < mid;
        }
        exact(e);
        return e.lo < mid;
    };
    const auto greater = [&](RefEdge &e, std::uint32_t mid) {
        if (e.lo > mid || e.hi <= mid) {
            return e.lo > mid;
        }
        exact(e);
        return e.lo > mid;
    };
    std::vector<Part> parts{{0, count - 1, seed}};
    while (!parts.empty()) {
        const Part p = parts.back();
        parts.pop_back();
        const int n = p.right - p.left + 1;
        if (n < 2) {
            continue;
        }
        if (n == 2) {
            RefEdge &l = edges[p.left];
            if (l.lo <= edges[p.right].hi) {
                exact(l);
                exact(edges[p.right]);
            }
            if (l.lo > edges[p.right].lo) {
                std::swap(edges[p.left], edges[p.right]);
            }
            continue;
        }
        const std::uint32_t t = p.seed & 31;
        const std::uint32_t rotated = t == 0 ? p.seed : (p.seed << t) | (p.seed >> (32 - t));
        const std::uint32_t s = p.seed + rotated + 3;
        RefEdge &pivot = edges[p.left + int(s % std::uint32_t(n))];
        exact(pivot);
        const std::uint32_t mid = pivot.lo;
        int il = p.left, ir = p.right;
        do {
            while (less(edges[il], mid)) {
                ++il;
            }
            while (greater(edges[ir], mid)) {
                --ir;
            }
            if (il <= ir) {
                std::swap(edges[il], edges[ir]);
                ++il;
                --ir;
            }
        } while (il <= ir);
        // Below a pivot under `top` the left part holds none of them.
        if (p.left < ir && mid == top && holds_top(p.left, ir)) {
            parts.push_back({p.left, ir, s});
        }
        if (il < p.right && (mid < top || holds_top(il, p.right))) {
            parts.push_back({il, p.right, s});
        }
    }
}

// The reference's passes over one mesh, in its order; each pass reads what the ones before it
// left in the members (Morten S. Mikkelsen, "Simulation of Bump Mapping on the GPU", 2008, and the
// reference implementation's mikktspace.c).
//
// Memory: triangles keep their input numbers (a degenerate one is flagged, and skipped where the
// reference has removed it), so a face's welded corners are read through the weld (rep) rather
// than copied; on a large mesh its derivatives are computed where they are read (once for each
// of its three groups) instead of kept, while a small one keeps them; one array of
// a word a corner is, in turn, the edges' neighbours, each corner's space and the output's
// indices. A corner's space is its group's (a group is one subgroup but in rare cases, whose
// spaces are kept apart), so the spaces take 12 bytes a group, not a corner.
struct MikkTSpace {
    MikkTSpace(Prepared &mesh, const BasisOptions &options, Basis &result)
        : m(mesh), out(result), threads(options.threads),
          indices_only_when_split(options.indices_only_when_split),
          lean_scratch(options.lean_scratch), nv(mesh.vertex_count()),
          nt_all(mesh.indices.size() / 3), given_n(working_normals(mesh)), rep(weld(mesh)) {}

    void run() {
        classify_triangles();
        derivatives();
        // The reference's unsorted last run of edges first, where its order matters; then every
        // other shared edge.
        std::uint32_t last_run = 0;
        std::vector<std::uint32_t> run_edges;
        if (reference_last_run_differs(last_run)) {
            run_edges = pair_last_run(last_run);
        }
        numbering.reset(); // its cells' corners: not read again
        release(first_code);
        release(last_code);
        pair_neighbours();
        for (const std::uint32_t e : run_edges) {
            link[e] = link[e] == kUnpairedLink ? kNoLink : link[e];
        }
        build_groups();
        group_spaces();
        degenerate_corners();
        release(group_faces);
        release(degenerate);
        release(kept);
        emit_vertices();
    }
    template <class V> static void release(V &v) { V().swap(v); }
    // A mesh whose scratch is worth keeping small (about 6 MB of derivatives and more) when the
    // caller asked for lean scratch: its derivatives are computed again where they are read;
    // otherwise (and for a small mesh) they are kept.
    bool large() const {
        constexpr std::size_t kLargeMesh = std::size_t(1) << 18; // triangles
        return lean_scratch && nt_all >= kLargeMesh;
    }

    // A corner's word (link) holds first the neighbour across its edge, then its space:
    static constexpr std::uint32_t kNoLink = UINT32_MAX;           // no neighbour; no space
    static constexpr std::uint32_t kUnpairedLink = UINT32_MAX - 1; // kUnpaired
    static constexpr std::uint32_t kSubgroupSpace = 1u << 31;      // | index into subgroup_spaces
    int neighbor(std::size_t e) const {
        return link[e] == kNoLink ? -1 : link[e] == kUnpairedLink ? kUnpaired : int(link[e]);
    }
    void set_neighbor(std::size_t e, int f) {
        link[e] = f == -1 ? kNoLink : f == kUnpaired ? kUnpairedLink : std::uint32_t(f);
    }

    Vec3 pos(std::uint32_t v) const { return load3(&m.positions[v * 3]); }
    /// The normal the reference projects with (as given).
    Vec3 nrm(std::uint32_t v) const { return load3(&given_n[v * 3]); }
    std::pair<float, float> st(std::uint32_t v) const {
        return {m.uvs[v * 2], 1.0f - m.uvs[v * 2 + 1]};
    }
    /// The welded vertex of corner c of face f.
    std::uint32_t corner(std::size_t f, std::size_t c) const { return rep[m.indices[f * 3 + c]]; }
    /// The welded vertices at the ends of edge e (corner e % 3 to the next one).
    std::pair<std::uint32_t, std::uint32_t> ends(std::size_t e) const {
        return {rep[m.indices[e]], rep[m.indices[e % 3 == 2 ? e - 2 : e + 1]]};
    }
    bool is_degenerate(std::size_t f) const { return flags[f] & kDegenerate; }
    int corner_of(std::uint32_t f, std::uint32_t vertex) const {
        return corner(f, 0) == vertex ? 0 : corner(f, 1) == vertex ? 1 : 2;
    }

    /// Degenerate triangles set aside; the reference's numbering bounds; every face's neighbours
    /// unknown.
    void classify_triangles() {
        // Degenerate triangles (two corners on one welded vertex, or at one position) take no part
        // in the groups; the good ones keep their order, as in the reference.
        flags.resize(nt_all);
        // For the reference's numbering (reference_last_run_differs, pair_last_run): each welded
        // vertex's first and last corner, and the bounding box of all corners.
        first_code.assign(nv, kNoCode);
        last_code.resize(nv);
        if (nt_all > 0) {
            box_lo = box_hi = pos(rep[m.indices[0]]);
        }
        for (std::size_t t = 0; t < nt_all; ++t) {
            const std::uint32_t a = corner(t, 0), b = corner(t, 1), c = corner(t, 2);
            const Vec3 pa = pos(a), pb = pos(b), pc = pos(c);
            const std::uint32_t code = std::uint32_t(t << 2);
            first_code[a] = std::min(first_code[a], code);
            first_code[b] = std::min(first_code[b], code + 1);
            first_code[c] = std::min(first_code[c], code + 2);
            last_code[a] = code; // triangles come in order: the last written is the last
            last_code[b] = code + 1;
            last_code[c] = code + 2;
            for (const Vec3 &p : {pa, pb, pc}) {
                box_lo = {std::min(box_lo.x, p.x), std::min(box_lo.y, p.y),
                          std::min(box_lo.z, p.z)};
                box_hi = {std::max(box_hi.x, p.x), std::max(box_hi.y, p.y),
                          std::max(box_hi.z, p.z)};
            }
            const auto same = [](Vec3 x, Vec3 y) { return x.x == y.x && x.y == y.y && x.z == y.z; };
            flags[t] = 0;
            if (a == b || a == c || b == c || same(pa, pb) || same(pa, pc) || same(pb, pc)) {
                degenerate.push_back(std::uint32_t(t));
                flags[t] = kDegenerate;
            }
        }
        nt = nt_all - degenerate.size();
        link.assign(nt_all * 3, kNoLink);
    }

    /// A face's first-order derivatives (unit, signed by its orientation) and its flags.
    struct Derivatives {
        Vec3 os, ot;
        std::uint8_t flags = kGroupWithAny;
    };
    Derivatives face_derivatives(std::size_t f) const {
        const std::uint32_t i0 = corner(f, 0), i1 = corner(f, 1), i2 = corner(f, 2);
        const Vec3 v1 = pos(i0), v2 = pos(i1), v3 = pos(i2);
        const auto [s1, t1] = st(i0);
        const auto [s2, t2] = st(i1);
        const auto [s3, t3] = st(i2);
        const float t21x = s2 - s1, t21y = t2 - t1, t31x = s3 - s1, t31y = t3 - t1;
        const Vec3 d1 = v2 - v1, d2 = v3 - v1;
        const float signed_area = t21x * t31y - t21y * t31x;
        const Vec3 os = t31y * d1 - t21y * d2;
        const Vec3 ot = -t31x * d1 + t21x * d2;
        Derivatives d;
        if (signed_area > 0) {
            d.flags |= kOrientPreserving;
        }
        if (not_zero(signed_area)) {
            const float abs_area = std::fabs(signed_area);
            const float len_os = length(os), len_ot = length(ot);
            const float sign = (d.flags & kOrientPreserving) ? 1.0f : -1.0f;
            if (not_zero(len_os)) {
                d.os = (sign / len_os) * os;
            }
            if (not_zero(len_ot)) {
                d.ot = (sign / len_ot) * ot;
            }
            // The derivatives' magnitudes |Os| / area and |Ot| / area must both be non-zero.
            if (not_zero(len_os / abs_area) && not_zero(len_ot / abs_area)) {
                d.flags &= std::uint8_t(~kGroupWithAny);
            }
        }
        return d;
    }

    /// Each face's orientation and whether it joins any group (in parallel: each from its own
    /// corners).
    void derivatives() {
        if (!large()) {
            kept.resize(nt_all);
        }
        parallel_for(nt_all, threads, [this](std::size_t begin, std::size_t end) {
            for (std::size_t f = begin; f < end; ++f) {
                if (!is_degenerate(f)) {
                    const Derivatives d = face_derivatives(f);
                    flags[f] = d.flags;
                    if (!kept.empty()) {
                        kept[f] = d;
                    }
                }
            }
        });
    }

    /// Neighbours across shared edges.
    void pair_neighbours() {
        // Neighbours across shared edges with opposite direction. Edges are bucketed by their lower
        // vertex in face order, so within a bucket the pairing follows the reference's sort by
        // (lower, upper, face): first unpaired match wins on non-manifold edges.
        HugeVector<std::uint32_t> start(nv + 1, 0);
        for (std::size_t f = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            for (std::size_t e = f * 3; e < f * 3 + 3; ++e) {
                const auto [a, b] = ends(e);
                ++start[std::min(a, b) + 1];
            }
        }
        for (std::size_t v = 0; v < nv; ++v) {
            start[v + 1] += start[v];
        }
        HugeVector<std::uint32_t> fill(start.begin(), start.end() - 1);
        ScratchVector<std::uint32_t> edges(nt * 3);
        for (std::size_t f = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            for (std::size_t e = f * 3; e < f * 3 + 3; ++e) {
                const auto [a, b] = ends(e);
                edges[fill[std::min(a, b)]++] = std::uint32_t(e);
            }
        }
        release(fill);
        // Each edge pairs with the first later unpaired edge of the bucket that runs the other
        // way. In a large bucket (a vertex that thousands of triangles share) the same matching
        // comes from one pass that pairs each edge with the earliest earlier unpaired edge
        // running the other way (a queue per direction), in linear rather than quadratic time.
        std::unordered_map<std::uint64_t, std::deque<std::uint32_t>> waiting;
        const auto directed = [](std::uint32_t from, std::uint32_t to) {
            return std::uint64_t(from) << 32 | to;
        };
        constexpr std::uint32_t kSmallBucket = 64;
        for (std::size_t v = 0; v < nv; ++v) {
            if (start[v + 1] - start[v] > kSmallBucket) {
                waiting.clear();
                for (std::uint32_t j = start[v]; j < start[v + 1]; ++j) {
                    const std::uint32_t eb = edges[j];
                    if (link[eb] != kNoLink) {
                        continue; // the reference's last run, paired already
                    }
                    const auto [b0, b1] = ends(eb);
                    auto it = waiting.find(directed(b1, b0));
                    if (it != waiting.end() && !it->second.empty()) {
                        const std::uint32_t ea = it->second.front();
                        it->second.pop_front();
                        set_neighbor(ea, int(eb / 3));
                        set_neighbor(eb, int(ea / 3));
                    } else {
                        waiting[directed(b0, b1)].push_back(eb);
                    }
                }
                continue;
            }
            for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
                const std::uint32_t ea = edges[i];
                if (link[ea] != kNoLink) {
                    continue;
                }
                const auto [a0, a1] = ends(ea);
                for (std::uint32_t j = i + 1; j < start[v + 1]; ++j) {
                    const std::uint32_t eb = edges[j];
                    const auto [b0, b1] = ends(eb);
                    if (b0 == a1 && b1 == a0 && link[eb] == kNoLink) {
                        set_neighbor(ea, int(eb / 3));
                        set_neighbor(eb, int(ea / 3));
                        break;
                    }
                }
            }
        }
    }

    /// Whether the reference's unsorted last run of edges can pair them otherwise than sorted
    /// edges do (pair_neighbours). That run holds the edges from the welded vertex with the
    /// highest number among lower ends of edges to vertices numbered higher; its order matters
    /// only when one of those vertices shares more than two of its edges, or it shares two and
    /// the run holds edges to another vertex too (they may lie between). The reference numbers a
    /// welded vertex with one of its corners, so only vertices with a late corner can be that
    /// one: only their cells of the reference's weld are numbered here.
    bool reference_last_run_differs(std::uint32_t &last_run) {
        if (nt == 0 || nt_all >= (std::size_t(1) << 29)) {
            return false; // the reference's numbers are int: meshes that large it cannot take
        }
        // Every edge's lower end is numbered at least its earliest corner: a lower bound for the
        // run's vertex, the highest over all edges (over the last triangles only, it can lie a
        // whole row of a grid lower, and every vertex of that row is then numbered).
        std::uint32_t bound = 0;
        for (std::size_t f = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            const std::uint32_t a = first_code[corner(f, 0)], b = first_code[corner(f, 1)],
                                c = first_code[corner(f, 2)];
            bound = std::max({bound, std::min(a, b), std::min(b, c), std::min(c, a)});
        }
        // The welded vertices that can be numbered at or above it: those with a corner there.
        std::vector<std::uint8_t> late(nv, 0);
        std::vector<std::uint32_t> late_vertices;
        for (std::size_t k = std::size_t(bound >> 2) * 3 + (bound & 3); k < nt_all * 3; ++k) {
            const std::uint32_t v = rep[m.indices[k]];
            if (!late[v]) {
                late[v] = 1;
                late_vertices.push_back(v);
            }
        }
        constexpr std::size_t kMostLate = 4096;
        if (late_vertices.size() > kMostLate) {
            return last_run_of_all(last_run); // not worth narrowing: number every vertex
        }
        ReferenceWeld numbers(m.positions.data(), m.indices, rep, box_lo, box_hi);
        std::vector<std::size_t> cells;
        cells.reserve(late_vertices.size());
        for (const std::uint32_t v : late_vertices) {
            cells.push_back(numbers.cell_of_vertex(v));
        }
        std::sort(cells.begin(), cells.end());
        cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
        numbers.number_cells(cells);
        // The edges between late vertices, as (lower number, upper number); the run is those with
        // the highest lower number.
        std::vector<std::pair<std::uint32_t, std::uint32_t>> run;
        std::uint32_t last = 0;
        const auto add = [&](std::uint32_t a, std::uint32_t b) {
            if (late[a] && late[b]) {
                const std::uint32_t na = numbers.number(a), nb = numbers.number(b);
                const std::uint32_t lower = std::min(na, nb);
                if (run.empty() || lower > last) {
                    run.clear();
                    last = lower;
                }
                if (lower == last) {
                    run.emplace_back(lower, std::max(na, nb));
                }
            }
        };
        // A triangle at a time (its edges in order), skipping those with at most one late corner.
        for (std::size_t f = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            const std::uint32_t a = corner(f, 0), b = corner(f, 1), c = corner(f, 2);
            if (late[a] + late[b] + late[c] < 2) {
                continue;
            }
            add(a, b);
            add(b, c);
            add(c, a);
        }
        std::sort(run.begin(), run.end());
        std::size_t most = 0;
        for (std::size_t i = 0; i < run.size();) {
            std::size_t j = i;
            while (j < run.size() && run[j] == run[i]) {
                ++j;
            }
            most = std::max(most, j - i);
            i = j;
        }
        const bool several = !run.empty() && run.front().second != run.back().second;
        last_run = last;
        return most > 2 || (most == 2 && several);
    }

    /// The reference's numbering of the welded vertices, made once for the mesh and numbering
    /// each cell of its weld when a vertex there is first asked for (pair_last_run), or all of
    /// them (last_run_of_all).
    ReferenceWeld &lazy_numbers() {
        if (!numbering) {
            numbering.emplace(m.positions.data(), m.indices, rep, box_lo, box_hi);
            numbering->index_cells();
        }
        return *numbering;
    }
    const ReferenceWeld &all_numbers() {
        ReferenceWeld &numbers = lazy_numbers();
        numbers.number_all();
        return numbers;
    }

    /// The number of the last run's vertex when every vertex is numbered (a mesh whose last
    /// corners belong to many welded vertices); true, as the run is then not looked at further.
    bool last_run_of_all(std::uint32_t &last_run) {
        const ReferenceWeld &numbers = all_numbers();
        last_run = 0;
        for (std::size_t f = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            for (std::size_t e = f * 3; e < f * 3 + 3; ++e) {
                const auto [a, b] = ends(e);
                last_run = std::max(last_run, std::min(numbers.number(a), numbers.number(b)));
            }
        }
        return true;
    }

    /// Pairs the edges of the reference's last run (lower vertex numbered `last_run`) as the
    /// reference does: in the order its quicksort on the lower vertex leaves them, each run of one
    /// edge then sorted on the face but the last, each edge paired with the first unpaired one
    /// running the other way that follows it in that run. The run's edges left unpaired are
    /// marked kUnpaired, so that pair_neighbours leaves them so. Returns the run's edges.
    std::vector<std::uint32_t> pair_last_run(std::uint32_t last_run) {
        ReferenceWeld &numbers = lazy_numbers();
        const std::size_t n = nt * 3;
        // The reference's edge array: the good faces' edges in order (degenerate ones removed).
        // Each edge's lower number lies between the lesser of its ends' first corners and the
        // lesser of their last ones.
        ScratchVector<RefEdge> edges(n);
        for (std::size_t f = 0, i = 0; f < nt_all; ++f) {
            if (is_degenerate(f)) {
                continue;
            }
            for (std::size_t e = f * 3; e < f * 3 + 3; ++e, ++i) {
                const auto [a, b] = ends(e);
                edges[i] = {std::min(first_code[a], first_code[b]),
                            std::min(last_code[a], last_code[b]), std::uint32_t(e)};
            }
        }
        const auto exact = [&](RefEdge &r) {
            if (r.lo != r.hi) {
                const auto [a, b] = ends(r.edge);
                r.lo = r.hi = std::min(numbers.number_lazily(a), numbers.number_lazily(b));
            }
        };
        constexpr std::uint32_t kSeed = 39871946; // the reference's INTERNAL_RND_SORT_SEED
        reference_quicksort_top(edges.data(), int(n), kSeed, last_run, exact);
        // The run is at the end, as in the reference's array; its runs of one edge but the last
        // sorted on the face (the edge's index, face * 3 + corner, sorts as the face).
        std::size_t first = n;
        while (first > 0) {
            exact(edges[first - 1]);
            if (edges[first - 1].lo != last_run) {
                break;
            }
            --first;
        }
        // Pairing a run is quadratic in its edges to one vertex, as the reference's is: a run
        // longer than any real mesh's (a hostile one, every triangle on the same few vertices)
        // keeps the sorted pairing instead.
        constexpr std::size_t kLongestRun = 4096;
        if (n - first > kLongestRun) {
            return {};
        }
        // The run's edges in its order, with their upper ends' numbers.
        struct RunEdge {
            std::uint32_t upper, edge;
        };
        std::vector<RunEdge> run(n - first);
        for (std::size_t i = first; i < n; ++i) {
            const auto [a, b] = ends(edges[i].edge);
            run[i - first] = {std::max(numbers.number_lazily(a), numbers.number_lazily(b)),
                              edges[i].edge};
        }
        const std::size_t count = run.size();
        for (std::size_t i = 0; i < count;) {
            std::size_t j = i;
            while (j < count && run[j].upper == run[i].upper) {
                ++j;
            }
            if (j < count) {
                std::sort(run.begin() + std::ptrdiff_t(i), run.begin() + std::ptrdiff_t(j),
                          [](const RunEdge &x, const RunEdge &y) { return x.edge < y.edge; });
            }
            i = j;
        }
        for (std::size_t i = 0; i < count; ++i) {
            const std::uint32_t ea = run[i].edge;
            if (link[ea] != kNoLink) {
                continue;
            }
            const auto [a0, a1] = ends(ea);
            for (std::size_t j = i + 1; j < count && run[j].upper == run[i].upper; ++j) {
                const std::uint32_t eb = run[j].edge;
                const auto [b0, b1] = ends(eb);
                if (b0 == a1 && b1 == a0 && link[eb] == kNoLink) {
                    set_neighbor(ea, int(eb / 3));
                    set_neighbor(eb, int(ea / 3));
                    break;
                }
            }
        }
        std::vector<std::uint32_t> run_edges(count);
        for (std::size_t i = 0; i < count; ++i) {
            std::uint32_t &l = link[run[i].edge];
            l = l == kNoLink ? kUnpairedLink : l;
            run_edges[i] = run[i].edge;
        }
        return run_edges;
    }

    /// Groups of faces around each vertex.
    void build_groups() {
        // Groups: around each vertex, the fan of triangles reachable over shared edges that agree
        // in orientation. A zero-area triangle takes the orientation of the first group that
        // reaches it (the reference's one order dependency, reproduced by visiting in the same
        // depth-first order).
        // A group lists its faces by their corner on its vertex, face << 2 | corner: faces below
        // 2^30 (32-bit indices, 3 a triangle, and every caller budgets far below that).
        assert(nt_all < (std::size_t(1) << 30));
        group_faces.reserve(nt * 3);
        std::vector<std::uint32_t> stack;
        const auto grow = [&](std::uint32_t vertex, bool orient, std::uint32_t first) {
            stack.clear();
            stack.push_back(first);
            while (!stack.empty()) {
                const std::uint32_t f = stack.back();
                stack.pop_back();
                std::uint8_t &fl = flags[f];
                const int c = corner_of(f, vertex);
                if (fl & (kGrouped << c)) {
                    continue; // already in this group, or in another
                }
                if ((fl & kGroupWithAny) && !(fl & kAnyGrouped)) {
                    fl = std::uint8_t((fl & ~kOrientPreserving) | (orient ? kOrientPreserving : 0));
                }
                if (bool(fl & kOrientPreserving) != orient) {
                    continue;
                }
                group_faces.push_back(f << 2 | std::uint32_t(c));
                fl = std::uint8_t(fl | kGrouped << c);
                const int left = neighbor(f * 3 + std::size_t(c));
                const int right = neighbor(f * 3 + std::size_t(c > 0 ? c - 1 : 2));
                // Depth first, left before right, as the reference's recursion.
                if (right >= 0) {
                    stack.push_back(std::uint32_t(right));
                }
                if (left >= 0) {
                    stack.push_back(std::uint32_t(left));
                }
            }
        };
        for (std::size_t f = 0; f < nt_all; ++f) {
            for (int c = 0; c < 3; ++c) {
                if (flags[f] & (kDegenerate | kGroupWithAny | kGrouped << c)) {
                    continue;
                }
                const std::uint32_t vertex = corner(f, std::size_t(c));
                const bool orient = flags[f] & kOrientPreserving;
                groups.push_back(
                    Group{vertex | (orient ? kGroupOrient : 0), std::uint32_t(group_faces.size())});
                flags[f] = std::uint8_t(flags[f] | kGrouped << c);
                group_faces.push_back(std::uint32_t(f << 2 | std::size_t(c)));
                const int left = neighbor(f * 3 + std::size_t(c));
                const int right = neighbor(f * 3 + std::size_t(c > 0 ? c - 1 : 2));
                if (left >= 0) {
                    grow(vertex, orient, std::uint32_t(left));
                }
                if (right >= 0) {
                    grow(vertex, orient, std::uint32_t(right));
                }
            }
        }
        assert(groups.size() < kSubgroupSpace);
    }
    std::size_t group_begin(std::size_t g) const { return groups[g].offset; }
    std::size_t group_end(std::size_t g) const {
        return g + 1 < groups.size() ? groups[g + 1].offset : group_faces.size();
    }

    /// Tangent spaces per group and subgroup: each corner's word becomes the space it takes.
    void group_spaces() {
        // Tangent spaces per group: each face's derivatives projected onto the vertex's normal
        // plane and weighted by the corner angle. The reference splits a group into subgroups of
        // faces whose projected derivatives are not exactly opposite (its 180 degree threshold: cos
        // > -1); faces are summed in ascending order, as the reference sorts them.
        // Each group reads the triangles' derivatives and writes only its own corners (a corner
        // is in one group), so groups are independent: in parallel. A group of several subgroups
        // (rare) is left to a second pass on one thread, which numbers their spaces in order.
        std::fill(link.begin(), link.end(), kNoLink); // the neighbours: not read again
        spaces.resize(groups.size());
        HugeVector<std::uint8_t> several(groups.size(), 0);
        parallel_for(groups.size(), threads, [&](std::size_t begin, std::size_t end) {
            GroupScratch s;
            for (std::size_t g = begin; g < end; ++g) {
                several[g] = !one_subgroup_space(g, s);
            }
        });
        GroupScratch s;
        for (std::size_t g = 0; g < groups.size(); ++g) {
            if (several[g]) {
                subgroup_spaces_of(g, s);
            }
        }
    }

    struct GroupScratch {
        std::vector<std::uint32_t> sorted;          // the group's faces (face << 2 | corner)
        std::vector<Vec3> proj_s, proj_t;           // their projected derivatives
        std::vector<std::uint32_t> members;         // a subgroup, as indices into sorted
        std::vector<std::uint32_t> member_faces;    // and its faces
        std::vector<Vec3> member_s;                 // and their projected derivatives
        std::vector<std::uint32_t> subgroup_faces;  // all subgroups of the group, back to back
        std::vector<std::uint32_t> subgroup_offset; // start of each subgroup in subgroup_faces
        std::vector<std::uint32_t> subgroup_space;  // its index in subgroup_spaces
    };

    // The group's faces in ascending order with their derivatives projected on its normal's
    // plane (each face's derivatives computed again here, from its corners).
    void gather(std::size_t g, Vec3 n, GroupScratch &s) const {
        s.sorted.assign(group_faces.begin() + std::ptrdiff_t(group_begin(g)),
                        group_faces.begin() + std::ptrdiff_t(group_end(g)));
        std::sort(s.sorted.begin(), s.sorted.end());
        const std::size_t k = s.sorted.size();
        s.proj_s.resize(k);
        s.proj_t.resize(k);
        for (std::size_t i = 0; i < k; ++i) {
            const std::uint32_t f = s.sorted[i] >> 2;
            const Derivatives d = kept.empty() ? face_derivatives(f) : kept[f];
            s.proj_s[i] = normalized_if_nonzero(d.os - dot(n, d.os) * n);
            s.proj_t[i] = normalized_if_nonzero(d.ot - dot(n, d.ot) * n);
        }
    }

    // The reference weights each face by acos of the clamped dot product of its projected
    // edges, taken in double and rounded to float. acosf is within an ulp of that and
    // cheaper; one ulp per weight only shows where the weighted derivatives nearly cancel
    // (fans of near-opposite faces), so such a sum is taken again with the reference's acos.
    // The faces are given by their corners on the group's vertex (face << 2 | corner), with
    // each one's derivative projected.
    Vec3 weighted_sum(const std::uint32_t *faces, const Vec3 *projected, std::size_t count, Vec3 n,
                      bool exact, float &weight) const {
        Vec3 sum;
        weight = 0;
        for (std::size_t i = 0; i < count; ++i) {
            const std::uint32_t t = faces[i] >> 2;
            if (flags[t] & kGroupWithAny) {
                continue; // only valid triangles contribute
            }
            const std::uint32_t c = faces[i] & 3;
            const Vec3 os = projected[i];
            const Vec3 p0 = pos(corner(t, c > 0 ? c - 1 : 2));
            const Vec3 p1 = pos(corner(t, c));
            const Vec3 p2 = pos(corner(t, c < 2 ? c + 1 : 0));
            Vec3 e1 = p0 - p1, e2 = p2 - p1;
            e1 = normalized_if_nonzero(e1 - dot(n, e1) * n);
            e2 = normalized_if_nonzero(e2 - dot(n, e2) * n);
            const float cosine = std::clamp(dot(e1, e2), -1.0f, 1.0f);
            const float angle = exact ? float(std::acos(double(cosine))) : std::acos(cosine);
            sum += angle * os;
            weight += angle;
        }
        return sum;
    }
    Vec3 evaluate(const std::uint32_t *faces, const Vec3 *projected, std::size_t count,
                  Vec3 n) const {
        constexpr float kCancellation = 1.0f / 64;
        float weight;
        Vec3 sum = weighted_sum(faces, projected, count, n, false, weight);
        if (!(length(sum) > kCancellation * weight)) {
            sum = weighted_sum(faces, projected, count, n, true, weight);
        }
        return normalized_if_nonzero(sum);
    }
    std::size_t corner_index(std::uint32_t face_corner) const {
        return std::size_t(face_corner >> 2) * 3 + (face_corner & 3);
    }

    // A group whose faces make one subgroup: its space, for each of its corners. False (nothing
    // written) when it has several.
    bool one_subgroup_space(std::size_t g, GroupScratch &s) {
        const Vec3 n = nrm(groups[g].vertex & ~kGroupOrient);
        gather(g, n, s);
        const std::size_t k = s.sorted.size();
        Vec3 mean_s, mean_t;
        for (std::size_t i = 0; i < k; ++i) {
            mean_s += s.proj_s[i];
            mean_t += s.proj_t[i];
        }
        // When every projected derivative lies within 89 degrees of the mean, no two can be
        // opposite, so the whole group is one subgroup (true of nearly every group).
        const float ls = length(mean_s), lt = length(mean_t);
        for (std::size_t i = 0; i < k; ++i) {
            if (!(dot(s.proj_s[i], mean_s) > 0.02f * ls && dot(s.proj_t[i], mean_t) > 0.02f * lt)) {
                return false;
            }
        }
        spaces[g] = evaluate(s.sorted.data(), s.proj_s.data(), k, n);
        for (const std::uint32_t f : s.sorted) {
            link[corner_index(f)] = std::uint32_t(g);
        }
        return true;
    }

    // A group of several subgroups: each corner takes the space of the faces whose projected
    // derivatives are not opposite its own (all of them for a face that joins any group).
    void subgroup_spaces_of(std::size_t g, GroupScratch &s) {
        constexpr float kThresholdCos = -1.0f;
        const bool orient = groups[g].vertex & kGroupOrient;
        const Vec3 n = nrm(groups[g].vertex & ~kGroupOrient);
        gather(g, n, s);
        const std::size_t k = s.sorted.size();
        s.subgroup_faces.clear();
        s.subgroup_offset.clear();
        s.subgroup_space.clear();
        for (std::size_t i = 0; i < k; ++i) {
            const std::uint32_t f = s.sorted[i];
            s.members.clear();
            for (std::size_t j = 0; j < k; ++j) {
                const std::uint32_t t = s.sorted[j];
                const bool any = ((flags[f >> 2] | flags[t >> 2]) & kGroupWithAny) != 0;
                if (any || f == t ||
                    (dot(s.proj_s[i], s.proj_s[j]) > kThresholdCos &&
                     dot(s.proj_t[i], s.proj_t[j]) > kThresholdCos)) {
                    s.members.push_back(std::uint32_t(j)); // ascending, as sorted is
                }
            }
            std::size_t l = 0;
            for (; l < s.subgroup_offset.size(); ++l) {
                const std::size_t begin = s.subgroup_offset[l];
                const std::size_t end = l + 1 < s.subgroup_offset.size() ? s.subgroup_offset[l + 1]
                                                                         : s.subgroup_faces.size();
                if (end - begin == s.members.size() &&
                    std::equal(s.members.begin(), s.members.end(),
                               s.subgroup_faces.begin() + std::ptrdiff_t(begin))) {
                    break;
                }
            }
            if (l == s.subgroup_offset.size()) {
                s.subgroup_offset.push_back(std::uint32_t(s.subgroup_faces.size()));
                s.subgroup_faces.insert(s.subgroup_faces.end(), s.members.begin(), s.members.end());
                s.member_faces.clear();
                s.member_s.clear();
                for (const std::uint32_t j : s.members) {
                    s.member_faces.push_back(s.sorted[j]);
                    s.member_s.push_back(s.proj_s[j]);
                }
                s.subgroup_space.push_back(std::uint32_t(subgroup_spaces.size()));
                subgroup_spaces.push_back(
                    {evaluate(s.member_faces.data(), s.member_s.data(), s.members.size(), n),
                     orient});
            }
            link[corner_index(f)] = kSubgroupSpace | s.subgroup_space[l];
        }
    }

    /// Degenerate triangles borrow a good corner's space.
    void degenerate_corners() {
        // A degenerate triangle's corner takes the space of the first good corner on the same
        // welded vertex.
        if (!degenerate.empty()) {
            HugeVector<std::uint32_t> first(nv, UINT32_MAX);
            for (std::size_t e = nt_all * 3; e-- > 0;) {
                if (!is_degenerate(e / 3)) {
                    first[rep[m.indices[e]]] = std::uint32_t(e);
                }
            }
            for (std::uint32_t t : degenerate) {
                for (int c = 0; c < 3; ++c) {
                    const std::uint32_t w = rep[m.indices[t * 3 + std::size_t(c)]];
                    if (first[w] != UINT32_MAX) {
                        link[t * 3 + std::size_t(c)] = link[first[w]];
                    }
                }
            }
        }
    }

    /// Corners into output vertices.
    void emit_vertices() {
        // Corners become output vertices: corners of one input vertex with equal frames share it,
        // others are appended as copies. Each corner's word turns from its space into its
        // output vertex: the output's indices. The normals are the prepared ones, moved.
        out.source_vertex.resize(nv);
        out.tangents.assign(nv * 4, 0.0f);
        // The unit normal of input vertex v: the prepared one, or made as prepare() makes it.
        const auto unit = [&](std::uint32_t v) {
            return m.normals.empty() ? unit_normal(load3(&m.given_normals[std::size_t(v) * 3]))
                                     : load3(&m.normals[std::size_t(v) * 3]);
        };
        release(flags);
        HugeVector<std::uint32_t> next_copy(nv, UINT32_MAX);
        HugeVector<std::uint8_t> used(nv, 0);
        std::vector<std::uint8_t> fell_back(nv, 0);
        for (std::size_t v = 0; v < nv; ++v) {
            out.source_vertex[v] = std::uint32_t(v);
        }
        for (std::size_t k = 0; k < nt_all * 3; ++k) {
            const std::uint32_t v = m.indices[k];
            const std::uint32_t space = link[k];
            Vec3 t;
            float w = -1.0f;
            if (space != kNoLink) {
                const bool sub = space & kSubgroupSpace;
                t = sub ? subgroup_spaces[space & ~kSubgroupSpace].os : spaces[space];
                const bool orient = sub ? subgroup_spaces[space & ~kSubgroupSpace].orient
                                        : bool(groups[space].vertex & kGroupOrient);
                w = orient ? 1.0f : -1.0f;
            }
            const bool fallback = space == kNoLink || !not_zero(t) || !finite(t);
            if (fallback) {
                // The reference leaves such corners at its default (1, 0, 0); dot3 gives them a
                // frame from the normal instead, and counts them.
                t = fallback_tangent(unit(v));
                w = 1.0f;
            }
            std::uint32_t o = v;
            if (used[v]) {
                for (;;) {
                    const float *have = &out.tangents[std::size_t(o) * 4];
                    if (have[0] == t.x && have[1] == t.y && have[2] == t.z && have[3] == w) {
                        break;
                    }
                    if (next_copy[o] == UINT32_MAX) {
                        const std::uint32_t copy = std::uint32_t(out.source_vertex.size());
                        out.source_vertex.push_back(v);
                        out.tangents.resize(out.tangents.size() + 4);
                        next_copy.push_back(UINT32_MAX);
                        fell_back.push_back(0);
                        next_copy[o] = copy;
                        o = copy;
                        float *dst = &out.tangents[std::size_t(o) * 4];
                        dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = w;
                        break;
                    }
                    o = next_copy[o];
                }
            } else {
                used[v] = 1;
                float *dst = &out.tangents[std::size_t(v) * 4];
                dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = w;
            }
            link[k] = o;
            fell_back[o] = fallback ? 1 : fell_back[o];
        }
        release(spaces);
        release(subgroup_spaces);
        release(groups);
        out.fallback_vertices = std::size_t(std::count(fell_back.begin(), fell_back.end(), 1));
        out.fallback = std::move(fell_back);
        const std::size_t total = out.source_vertex.size();
        if (m.normals.empty()) {
            // Given normals made unit here, once the passes that read them as given are done.
            make_unit_normals(m, threads);
        }
        out.normals = std::move(m.normals);
        // Input vertices no triangle uses get a frame from their normal (not counted: nothing is
        // drawn with them).
        for (std::size_t v = 0; v < nv; ++v) {
            if (!used[v]) {
                const Vec3 t = fallback_tangent(load3(&out.normals[v * 3]));
                float *dst = &out.tangents[v * 4];
                dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = 1.0f;
            }
        }
        out.normals.resize(total * 3);
        for (std::size_t o = nv; o < total; ++o) {
            std::memcpy(&out.normals[o * 3], &out.normals[std::size_t(out.source_vertex[o]) * 3],
                        12);
        }
        out.split_vertices = total - nv;
        // Nothing split and the normals were given: every corner kept its input vertex, so the
        // indices are the input's, which the caller may keep instead.
        if (indices_only_when_split && total == nv && !m.flat) {
            release(link);
        } else {
            out.indices = std::move(link);
        }
    }

    // A group: the welded vertex it is around (kGroupOrient set where it preserves orientation)
    // and where its faces start in group_faces (they end where the next group's start).
    static constexpr std::uint32_t kGroupOrient = 1u << 31;
    struct Group {
        std::uint32_t vertex, offset;
    };
    struct SubgroupSpace {
        Vec3 os;
        bool orient;
    };

    Prepared &m;
    Basis &out;
    const int threads;
    const bool indices_only_when_split;
    const bool lean_scratch;
    const std::size_t nv, nt_all;
    const float *given_n; // 3 a vertex: the normals as given
    const ScratchVector<std::uint32_t> rep;
    HugeVector<std::uint32_t> first_code;   // by welded vertex: its first corner's number
    ScratchVector<std::uint32_t> last_code; // and its last (set where it has corners)
    Vec3 box_lo, box_hi;                    // of all corners
    std::optional<ReferenceWeld> numbering; // lazy_numbers()
    std::vector<std::uint32_t> degenerate;  // the degenerate triangles, in order
    std::size_t nt = 0;                     // good triangles
    HugeVector<std::uint8_t> flags;         // by triangle
    ScratchVector<Derivatives> kept;        // by triangle of a small mesh (else empty)
    // By corner of the input: the neighbour across its edge (build_groups), then its space
    // (group_spaces: a group, or kSubgroupSpace | a subgroup), then its output vertex.
    std::vector<std::uint32_t> link;
    HugeVector<Group> groups;
    HugeVector<std::uint32_t> group_faces;
    ScratchVector<Vec3> spaces;                 // by group of one subgroup: its tangent
    std::vector<SubgroupSpace> subgroup_spaces; // the others'
};

} // namespace

void mikktspace(Prepared &m, const BasisOptions &options, Basis &out) {
    MikkTSpace(m, options, out).run();
}

} // namespace dot3::basis_detail
