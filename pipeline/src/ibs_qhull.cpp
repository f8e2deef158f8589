// The qhull adapter (libqhull_r): the only file that includes qhull. One Delaunay
// triangulation per call ("d Qbb Qt Qz"), then a walk around every body-object Delaunay
// edge: the circumcentres of the tetrahedra around an edge, in order, are the vertices of
// its dual Voronoi ridge. Circumcentres are computed lazily, only for tetrahedra around kept
// edges (IBS-NOTES: cheaper than qh_setvoronoi_all), from our own double coordinates.
#include <bisector/pipeline/ibs.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace bisector::pipeline {
namespace {

// Qbb: scale the paraboloid coordinate (less round-off). Qt: triangulate merged
// (cospherical) regions so every facet is a tetrahedron. Qz: a point at infinity, as qhull
// recommends for cospherical input (cylinder rings, the shell sphere).
constexpr const char* kFlags = "qhull d Qbb Qt Qz";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One qhull run with its error text captured; frees everything on destruction.
class QhullRun {
 public:
  explicit QhullRun(const std::vector<Eigen::Vector3d>& pts) : coords_(3 * pts.size()) {
    for (size_t i = 0; i < pts.size(); ++i)
      for (int d = 0; d < 3; ++d) coords_[3 * i + d] = pts[i][d];
    err_ = open_memstream(&err_buf_, &err_len_);
    qh_zero(qh_, err_);
    char flags[64];
    std::snprintf(flags, sizeof flags, "%s", kFlags);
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

Status check_sites(const std::vector<Eigen::Vector3d>& pts) {
  for (size_t i = 0; i < pts.size(); ++i)
    if (!pts[i].allFinite())
      return Error{"site " + std::to_string(i) + " is not finite", "ibs", {}, {}};
  return {};
}

}  // namespace

Result<int> delaunay_only(const std::vector<Eigen::Vector3d>& points) {
  if (auto s = check_sites(points); !s) return s.error();
  QhullRun run(points);
  if (!run.ok()) return run.error();
  return static_cast<int>(run.qh()->num_facets);
}

Result<Ibs> compute_ibs(const IbsSites& sites) {
  if (auto s = check_sites(sites.points); !s) return s.error();
  Ibs ibs;
  if (sites.body <= 0 || sites.object <= 0) return ibs;  // nothing to bisect
  const int n = static_cast<int>(sites.points.size());
  const int body_end = sites.body, object_end = sites.body + sites.object;
  const auto t0 = std::chrono::steady_clock::now();
  QhullRun run(sites.points);
  ibs.qhull_seconds = seconds_since(t0);
  if (!run.ok()) return run.error();
  const auto t1 = std::chrono::steady_clock::now();
  qhT* qh = run.qh();

  // Site kinds: 0 body, 1 object, 2 shell, 3 the point at infinity (id n, from Qz).
  auto kind = [&](int id) { return id < body_end ? 0 : id < object_end ? 1 : id < n ? 2 : 3; };
  auto ids_of = [&](facetT* f, int* ids) {
    int k = 0;
    vertexT *vertex, **vertexp;
    FOREACHvertex_(f->vertices) {
      if (k == 4) return 5;
      ids[k++] = qh_pointid(qh, vertex->point);
    }
    return k;
  };

  // Every body-object Delaunay edge once, with one tetrahedron that holds it.
  struct EdgeRef {
    int b, o;
    facetT* f;
  };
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

  // Lazily computed circumcentres, by facet id: -1 not yet, -2 degenerate (flat tetrahedron).
  std::vector<int> centre_of(qh->facet_id + 1, -1);
  auto centre = [&](facetT* f, const int* ids) {
    int& slot = centre_of[f->id];
    if (slot != -1) return slot;
    const Eigen::Vector3d& a = sites.points[ids[0]];
    const Eigen::Vector3d u = sites.points[ids[1]] - a, v = sites.points[ids[2]] - a,
                          w = sites.points[ids[3]] - a;
    const Eigen::Vector3d vw = v.cross(w), wu = w.cross(u), uv = u.cross(v);
    const double det = u.dot(vw);
    if (!(std::abs(det) > 1e-14 * u.norm() * v.norm() * w.norm())) return slot = -2;
    const Eigen::Vector3d c =
        a + (u.squaredNorm() * vw + v.squaredNorm() * wu + w.squaredNorm() * uv) / (2.0 * det);
    if (!c.allFinite()) return slot = -2;
    slot = static_cast<int>(ibs.vertices.size());
    ibs.vertices.push_back(c);
    return slot;
  };

  std::vector<int> ring;
  for (const EdgeRef& e : edges) {
    ring.clear();
    int ids[4];
    ids_of(e.f, ids);
    int pivot = -1;
    for (int id : ids)
      if (id != e.b && id != e.o) pivot = id;  // enter as if through face (b, o, pivot)
    facetT* cur = e.f;
    bool open = false;
    for (int step = 0; step < 4096; ++step) {
      if (cur->upperdelaunay || ids_of(cur, ids) != 4) {
        open = true;
        break;
      }
      int x = -1, kp = -1;
      for (int k = 0; k < 4; ++k) {
        if (kind(ids[k]) >= 2) open = true;  // touches the shell or infinity
        if (ids[k] == pivot) kp = k;
        else if (ids[k] != e.b && ids[k] != e.o) x = ids[k];
      }
      if (open || kp < 0 || x < 0) {
        open = true;
        break;
      }
      // A flat tetrahedron (from triangulating a merged cospherical region) has no centre
      // of its own; its region's centre is that of its neighbours in the same region.
      const int c = centre(cur, ids);
      if (c >= 0 && (ring.empty() || ring.back() != c)) ring.push_back(c);
      // Leave through face (b, o, x): for a simplicial facet, neighbour k is opposite vertex
      // k. Check it holds b, o and x, and search the neighbours if qhull ordered otherwise.
      auto holds = [&](facetT* f) {
        int fid[4];
        if (ids_of(f, fid) != 4) return false;
        int hits = 0;
        for (int id : fid) hits += (id == e.b) + (id == e.o) + (id == x);
        return hits == 3;
      };
      facetT* next = SETelemt_(cur->neighbors, kp, facetT);
      if (!next || !holds(next)) {
        next = nullptr;
        facetT *neighbor, **neighborp;
        FOREACHneighbor_(cur) {
          if (neighbor != cur && holds(neighbor)) {
            next = neighbor;
            break;
          }
        }
      }
      if (!next) {
        open = true;
        break;
      }
      pivot = x;
      cur = next;
      if (cur == e.f) break;
    }
    if (cur != e.f) open = true;  // did not close (step limit): never loop forever
    if (open || ring.size() < 3) {
      ++ibs.dropped_open;
      continue;
    }
    IbsRidge r;
    r.body_site = e.b;
    r.object_site = e.o;
    const Eigen::Vector3d& pb = sites.points[e.b];
    const Eigen::Vector3d& po = sites.points[e.o];
    const double sep = (po - pb).norm();
    if (!(sep > 0.0)) continue;
    r.normal = (po - pb) / sep;
    const Eigen::Vector3d& p0 = ibs.vertices[ring[0]];
    double signed_area = 0.0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (size_t k = 1; k + 1 < ring.size(); ++k) {
      const Eigen::Vector3d& p1 = ibs.vertices[ring[k]];
      const Eigen::Vector3d& p2 = ibs.vertices[ring[k + 1]];
      const double a = 0.5 * (p1 - p0).cross(p2 - p0).dot(r.normal);
      signed_area += a;
      moment += a * (p0 + p1 + p2) / 3.0;
    }
    if (!(std::abs(signed_area) > 0.0)) continue;  // degenerate polygon: no surface
    if (signed_area < 0) std::reverse(ring.begin(), ring.end());  // counter-clockwise about n
    r.area = std::abs(signed_area);
    r.centre = moment / signed_area;
    r.distance = (r.centre - pb).norm();
    r.first = static_cast<int>(ibs.polygon.size());
    r.count = static_cast<int>(ring.size());
    ibs.polygon.insert(ibs.polygon.end(), ring.begin(), ring.end());
    ibs.ridges.push_back(r);
  }
  ibs.walk_seconds = seconds_since(t1);
  return ibs;
}

}  // namespace bisector::pipeline
