// The qhull adapter (libqhull_r): the only file that includes qhull. One Delaunay
// triangulation per call ("d Qbb Qt Qz"), then a walk around every body-object Delaunay
// edge: the circumcentres of the tetrahedra around an edge, in order, are the vertices of
// its dual Voronoi ridge. Circumcentres are computed lazily, only for tetrahedra around kept
// edges (IBS-NOTES: cheaper than qh_setvoronoi_all), from our own double coordinates. Ridges
// are then cut back by the sites left out of the diagram (IbsSites::left_out) and start at a
// fixed vertex, so a ridge is the same polygon whatever else is or is not in the diagram.
#include <bisector/pipeline/ibs.h>

#include "point_tree.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>


extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace bisector::pipeline {
namespace {

// Qbb: scale the paraboloid coordinate (less round-off). Qt: triangulate merged
// (cospherical) regions so every facet is a tetrahedron. Qz: a point at infinity, as qhull
// recommends for cospherical input (cylinder rings, the shell sphere). Measured on the
// benchmark's sites: with an exactly spherical shell qhull spent a third of its time merging
// facets over it (fibonacci_shell now moves the sites off the sphere by 1e-9 of its radius);
// with that, dropping Qt or Qz, adding Q0, Q3, Q4, Q5, Q8, Q11, Q12 or C-0, or joggling (QJ)
// changes the time by less than the noise, and neither does reordering the input (Morton
// order, shuffled). Q0 (no merging) used to stop with precision errors on most frames.
constexpr const char* kFlags = "qhull d Qbb Qt Qz";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One qhull run with its error text captured; frees everything on destruction.
class QhullRun {
 public:
  QhullRun(const std::vector<Eigen::Vector3d>& pts, const char* options) : coords_(3 * pts.size()) {
    for (size_t i = 0; i < pts.size(); ++i)
      for (int d = 0; d < 3; ++d) coords_[3 * i + d] = pts[i][d];
    err_ = open_memstream(&err_buf_, &err_len_);
    qh_zero(qh_, err_);
    char flags[64];
    std::snprintf(flags, sizeof flags, "%s", options);
    exitcode_ = qh_new_qhull(qh_, 3, static_cast<int>(pts.size()), coords_.data(), False, flags,
                             nullptr, err_);
    if (exitcode_ == 0 && qh_->TRIangulate && !qh_->hasTriangulation) {
      // qh_triangulate may report an error through qhull's longjmp: catch it here.
      exitcode_ = setjmp(qh_->errexit);
      if (exitcode_ == 0) {
        qh_->NOerrexit = False;
        qh_triangulate(qh_);
      }
      qh_->NOerrexit = True;
    }
  }
  ~QhullRun() {
    qh_freeqhull(qh_, !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(qh_, &curlong, &totlong);
    if (err_) std::fclose(err_);
    std::free(err_buf_);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;

  bool ok() const { return exitcode_ == 0; }
  Error error() {
    std::fflush(err_);
    std::string text(err_buf_ ? err_buf_ : "", err_len_);
    // Keep qhull's own explanation (first lines), not its long option dump.
    size_t cut = 0;
    for (int lines = 0; lines < 4 && cut != std::string::npos; ++lines)
      cut = text.find('\n', cut == 0 ? 0 : cut + 1);
    if (cut != std::string::npos) text.resize(cut);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    if (text.empty()) text = "exit code " + std::to_string(exitcode_);
    return Error{"qhull failed: " + text, "qhull", {}, {}};
  }
  qhT* qh() { return qh_; }

 private:
  std::vector<double> coords_;
  qhT qh_storage_;
  qhT* qh_ = &qh_storage_;
  FILE* err_ = nullptr;
  char* err_buf_ = nullptr;
  size_t err_len_ = 0;
  int exitcode_ = 0;
};

std::unique_ptr<QhullRun> delaunay(const std::vector<Eigen::Vector3d>& pts) {
  return std::make_unique<QhullRun>(pts, kFlags);
}

// A k-d tree over the left-out sites (nanoflann): the ones strictly inside a ball.
class LeftOutTree {
 public:
  explicit LeftOutTree(const std::vector<Eigen::Vector3d>& pts) : cloud_{&pts} {
    if (!pts.empty()) {
      tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      tree_->buildIndex();
    }
  }
  /// Appends the indices of the sites with |site - c|^2 < r2.
  void inside(const Eigen::Vector3d& c, double r2, std::vector<int>& out) const {
    if (!tree_) return;
    std::vector<std::pair<unsigned, double>> found;
    tree_->radiusSearch(c.data(), r2, found, nanoflann::SearchParams(32, 0.0f, false));
    for (const auto& f : found)
      if (f.second < r2) out.push_back(static_cast<int>(f.first));
  }

 private:
  using Tree = PointTree;
  PointCloud cloud_;
  std::unique_ptr<Tree> tree_;
};

Status check_sites(const std::vector<Eigen::Vector3d>& pts) {
  for (size_t i = 0; i < pts.size(); ++i)
    if (!pts[i].allFinite())
      return Error{"site " + std::to_string(i) + " is not finite", "ibs", {}, {}};
  return {};
}

// The ridges of one Delaunay triangulation (the diagram's dual): every body-object edge's ring
// of tetrahedra, walked around it, gives its Voronoi polygon; cut back by the left-out sites,
// oriented and measured. Appends to `ibs`.
class RidgeBuilder {
 public:
  RidgeBuilder(const IbsSites& sites, qhT* qh, Ibs& ibs)
      : sites_(sites), qh_(qh), ibs_(ibs), n_(static_cast<int>(sites.points.size())),
        body_end_(sites.body), object_end_(sites.body + sites.object), left_out_(sites.left_out),
        centre_of_(qh->facet_id + 1, -1) {}

  void run() {
    for (const EdgeRef& e : body_object_edges()) {
      if (!walk(e)) {
        ++ibs_.dropped_open;
        continue;
      }
      add_ridge(e);
    }
  }

 private:
  struct EdgeRef {
    int b, o;
    facetT* f;
  };

  // Site kinds: 0 body, 1 object, 2 shell, 3 the point at infinity (id n, from Qz).
  int kind(int id) const { return id < body_end_ ? 0 : id < object_end_ ? 1 : id < n_ ? 2 : 3; }

  // The point ids of a tetrahedron's 4 vertices; returns how many it has (5: more than 4).
  int ids_of(facetT* f, int* ids) const {
    qhT* qh = qh_;
    int k = 0;
    vertexT *vertex, **vertexp;
    FOREACHvertex_(f->vertices) {
      if (k == 4) return 5;
      ids[k++] = qh_pointid(qh, vertex->point);
    }
    return k;
  }

  // Every body-object Delaunay edge once, with one tetrahedron that holds it.
  std::vector<EdgeRef> body_object_edges() const {
    qhT* qh = qh_;
    std::vector<EdgeRef> edges;
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      int ids[4];
      if (ids_of(facet, ids) != 4) continue;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          if (kind(ids[i]) == 0 && kind(ids[j]) == 1) edges.push_back({ids[i], ids[j], facet});
    }
    std::sort(edges.begin(), edges.end(), [](const EdgeRef& a, const EdgeRef& b) {
      return a.b != b.b ? a.b < b.b : a.o < b.o;
    });
    edges.erase(std::unique(edges.begin(), edges.end(),
                            [](const EdgeRef& a, const EdgeRef& b) { return a.b == b.b && a.o == b.o; }),
                edges.end());
    return edges;
  }

  // A tetrahedron's circumcentre, computed once, by facet id: its index in ibs.vertices, or -2
  // (degenerate: a flat tetrahedron). Per vertex: whether its tetrahedron has a shell site, and
  // its squared circumradius.
  int centre(facetT* f, const int* ids) {
    int& slot = centre_of_[f->id];
    if (slot != -1) return slot;
    const auto& pts = sites_.points;
    const Eigen::Vector3d& a = pts[ids[0]];
    const Eigen::Vector3d u = pts[ids[1]] - a, v = pts[ids[2]] - a, w = pts[ids[3]] - a;
    const Eigen::Vector3d vw = v.cross(w), wu = w.cross(u), uv = u.cross(v);
    const double det = u.dot(vw);
    if (!(std::abs(det) > 1e-14 * u.norm() * v.norm() * w.norm())) return slot = -2;
    const Eigen::Vector3d c = a + (u.squaredNorm() * vw + v.squaredNorm() * wu + w.squaredNorm() * uv) / (2.0 * det);
    if (!c.allFinite()) return slot = -2;
    slot = static_cast<int>(ibs_.vertices.size());
    ibs_.vertices.push_back(c);
    bool shell = false;
    for (int k = 0; k < 4; ++k) shell = shell || kind(ids[k]) == 2;
    vertex_shell_.push_back(shell);
    vertex_r2_.push_back((c - a).squaredNorm());
    return slot;
  }

  // The left-out sites inside vertex v's circumsphere (those that would have cut it away),
  // looked up once.
  void near_vertex(int v) {
    if (static_cast<int>(near_first_.size()) <= v) {
      near_first_.resize(ibs_.vertices.size() + 1, -1);
      near_count_.resize(ibs_.vertices.size() + 1, 0);
    }
    if (near_first_[v] < 0) {
      near_first_[v] = static_cast<int>(near_ids_.size());
      left_out_.inside(ibs_.vertices[v], vertex_r2_[v] * (1.0 + 1e-9), near_ids_);
      near_count_[v] = static_cast<int>(near_ids_.size()) - near_first_[v];
    }
  }

  // The tetrahedron after `cur` around edge (b, o), leaving through face (b, o, x), or null.
  facetT* next_around(facetT* cur, const EdgeRef& e, int kp, int x) const {
    auto holds = [&](facetT* f) {
      int fid[4];
      if (ids_of(f, fid) != 4) return false;
      int hits = 0;
      for (int id : fid) hits += (id == e.b) + (id == e.o) + (id == x);
      return hits == 3;
    };
    // For a simplicial facet, neighbour k is opposite vertex k. Check it holds b, o and x, and
    // search the neighbours if qhull ordered otherwise.
    facetT* next = SETelemt_(cur->neighbors, kp, facetT);
    if (next && holds(next)) return next;
    facetT *neighbor, **neighborp;
    FOREACHneighbor_(cur) {
      if (neighbor != cur && holds(neighbor)) return neighbor;
    }
    return nullptr;
  }

  // Walks the ring of tetrahedra around edge e into ring_ (their circumcentres); false when the
  // ridge is open (unbounded, or on the shell with nothing to cut it back) or has under 3 corners.
  bool walk(const EdgeRef& e) {
    ring_.clear();
    int ids[4];
    ids_of(e.f, ids);
    int pivot = -1;
    for (int id : ids)
      if (id != e.b && id != e.o) pivot = id;  // enter as if through face (b, o, pivot)
    facetT* cur = e.f;
    bool shell = false;
    for (int step = 0; step < 4096; ++step) {
      if (cur->upperdelaunay || ids_of(cur, ids) != 4) return false;
      int x = -1, kp = -1;
      bool open = false;
      for (int k = 0; k < 4; ++k) {
        if (kind(ids[k]) == 3) open = true;  // the point at infinity
        if (kind(ids[k]) == 2) shell = true;
        if (ids[k] == pivot) kp = k;
        else if (ids[k] != e.b && ids[k] != e.o) x = ids[k];
      }
      // Without left-out sites a ridge that touches the shell is dropped as it is; with them
      // it is walked on, since cutting it back may leave it clear of the shell.
      if (shell && sites_.left_out.empty()) open = true;
      if (open || kp < 0 || x < 0) return false;
      // A flat tetrahedron (from triangulating a merged cospherical region) has no centre
      // of its own; its region's centre is that of its neighbours in the same region.
      const int c = centre(cur, ids);
      if (c >= 0 && (ring_.empty() || ring_.back() != c)) ring_.push_back(c);
      facetT* next = next_around(cur, e, kp, x);
      if (!next) return false;
      pivot = x;
      cur = next;
      if (cur == e.f) return ring_.size() >= 3;
    }
    return false;  // did not close (step limit): never loop forever
  }

  // Cuts poly_ back to where no left-out site is nearer than body site pb: the ridge of the full
  // diagram. (A convex polygon meets the half-space nearer a site s iff one of its vertices
  // does, so the sites inside the vertices' circumspheres are all that can cut it.) Returns
  // false, counted, when nothing or only a ridge on the shell is left.
  bool cut_back(const Eigen::Vector3d& pb) {
    cut_.clear();
    for (int v : ring_) {
      near_vertex(v);
      for (int k = 0; k < near_count_[v]; ++k) cut_.push_back(near_ids_[near_first_[v] + k]);
    }
    std::sort(cut_.begin(), cut_.end());
    cut_.erase(std::unique(cut_.begin(), cut_.end()), cut_.end());
    for (int q : cut_) {
      clip(pb, sites_.left_out[q]);
      if (poly_.size() < 3) break;
    }
    if (!cut_.empty()) ++ibs_.clipped;
    if (poly_.size() < 3) {
      ++ibs_.dropped_clipped;
      return false;
    }
    for (int t : tag_)
      if (t >= 0 && vertex_shell_[t]) {
        ++ibs_.dropped_open;
        return false;
      }
    return true;
  }

  // Keeps the part of poly_ with |x - b| <= |x - s|: (x - (b + s) / 2) . (s - b) <= 0.
  void clip(const Eigen::Vector3d& pb, const Eigen::Vector3d& ps) {
    const Eigen::Vector3d nrm = ps - pb, mid = 0.5 * (ps + pb);
    next_poly_.clear();
    next_tag_.clear();
    const size_t m = poly_.size();
    for (size_t k = 0; k < m; ++k) {
      const Eigen::Vector3d& p0 = poly_[k];
      const Eigen::Vector3d& p1 = poly_[(k + 1) % m];
      const double d0 = (p0 - mid).dot(nrm), d1 = (p1 - mid).dot(nrm);
      if (d0 <= 0.0) {
        next_poly_.push_back(p0);
        next_tag_.push_back(tag_[k]);
      }
      if ((d0 < 0.0 && d1 > 0.0) || (d0 > 0.0 && d1 < 0.0)) {
        next_poly_.push_back(p0 + (d0 / (d0 - d1)) * (p1 - p0));
        next_tag_.push_back(-1);
      }
    }
    poly_.swap(next_poly_);
    tag_.swap(next_tag_);
  }

  // poly_'s signed area about `normal` and its first moment, fanned from its first vertex.
  std::pair<double, Eigen::Vector3d> fan(const Eigen::Vector3d& normal) const {
    double signed_area = 0.0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    const Eigen::Vector3d& p0 = poly_[0];
    for (size_t k = 1; k + 1 < poly_.size(); ++k) {
      const Eigen::Vector3d& p1 = poly_[k];
      const Eigen::Vector3d& p2 = poly_[k + 1];
      const double a = 0.5 * (p1 - p0).cross(p2 - p0).dot(normal);
      signed_area += a;
      moment += a * (p0 + p1 + p2) / 3.0;
    }
    return {signed_area, moment};
  }

  // The ridge of walked edge e: cut back, started at a canonical vertex, counter-clockwise
  // about its normal, measured, and appended with its new vertices.
  void add_ridge(const EdgeRef& e) {
    IbsRidge r;
    r.body_site = e.b;
    r.object_site = e.o;
    const Eigen::Vector3d& pb = sites_.points[e.b];
    const Eigen::Vector3d& po = sites_.points[e.o];
    const double sep = (po - pb).norm();
    if (!(sep > 0.0)) return;
    r.normal = (po - pb) / sep;
    if (ring_.size() > 1 && ring_.front() == ring_.back()) ring_.pop_back();
    poly_.clear();
    tag_.clear();
    for (int v : ring_) {
      poly_.push_back(ibs_.vertices[v]);
      tag_.push_back(v);
    }
    if (!sites_.left_out.empty() && !cut_back(pb)) return;
    // Start at the vertex lowest along a fixed generic direction: a start that does not depend
    // on where qhull's facet list put the walk's first tetrahedron, nor on sites left out
    // elsewhere, so a ridge gets the same area, centre and fan triangles (hence PFH points) in
    // any diagram it is a ridge of.
    const Eigen::Vector3d start_dir = Eigen::Vector3d(1.0, 1.6180339887, 2.6180339887).normalized();
    size_t first = 0;
    for (size_t k = 1; k < poly_.size(); ++k)
      if (poly_[k].dot(start_dir) < poly_[first].dot(start_dir)) first = k;
    std::rotate(poly_.begin(), poly_.begin() + first, poly_.end());
    std::rotate(tag_.begin(), tag_.begin() + first, tag_.end());
    auto [signed_area, moment] = fan(r.normal);
    if (!(std::abs(signed_area) > 0.0)) return;  // degenerate polygon: no surface
    if (signed_area < 0) {  // counter-clockwise about n, from the same start
      std::reverse(poly_.begin() + 1, poly_.end());
      std::reverse(tag_.begin() + 1, tag_.end());
      std::tie(signed_area, moment) = fan(r.normal);
    }
    r.area = std::abs(signed_area);
    r.centre = moment / signed_area;
    r.distance = (r.centre - pb).norm();
    r.first = static_cast<int>(ibs_.polygon.size());
    r.count = static_cast<int>(poly_.size());
    for (size_t k = 0; k < poly_.size(); ++k) {
      if (tag_[k] < 0) {
        tag_[k] = static_cast<int>(ibs_.vertices.size());
        ibs_.vertices.push_back(poly_[k]);
        vertex_shell_.push_back(0);
        vertex_r2_.push_back((poly_[k] - pb).squaredNorm());
      }
      ibs_.polygon.push_back(tag_[k]);
    }
    ibs_.ridges.push_back(r);
  }

  const IbsSites& sites_;
  qhT* qh_;
  Ibs& ibs_;
  const int n_, body_end_, object_end_;
  const LeftOutTree left_out_;
  std::vector<int> centre_of_;  // by facet id: -1 not yet, -2 degenerate, else a vertex
  std::vector<char> vertex_shell_;
  std::vector<double> vertex_r2_;
  std::vector<int> near_first_, near_count_, near_ids_;
  std::vector<int> ring_, cut_;
  std::vector<Eigen::Vector3d> poly_, next_poly_;
  std::vector<int> tag_, next_tag_;  // per polygon vertex: its index in ibs.vertices, or -1 (new)
};

}  // namespace

Result<int> delaunay_only(const std::vector<Eigen::Vector3d>& points) {
  if (auto s = check_sites(points); !s) return s.error();
  auto run = delaunay(points);
  if (!run->ok()) return run->error();
  return static_cast<int>(run->qh()->num_facets);
}

Result<Ibs> compute_ibs(const IbsSites& sites) {
  if (auto s = check_sites(sites.points); !s) return s.error();
  if (auto s = check_sites(sites.left_out); !s) return Error{"left-out " + s.error().message, "ibs", {}, {}};
  Ibs ibs;
  if (sites.body <= 0 || sites.object <= 0) return ibs;  // nothing to bisect
  const auto t0 = std::chrono::steady_clock::now();
  auto run = delaunay(sites.points);
  ibs.qhull_seconds = seconds_since(t0);
  if (!run->ok()) return run->error();
  const auto t1 = std::chrono::steady_clock::now();
  RidgeBuilder(sites, run->qh(), ibs).run();
  ibs.walk_seconds = seconds_since(t1);
  return ibs;
}

}  // namespace bisector::pipeline
