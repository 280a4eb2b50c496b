#include "forward/tracer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>

#include "forward/absorption.h"
#include "forward/beam_split.h"
#include "forward/narrow_facets.h"
#include "forward/optics/stokes_frame.h"
#include "forward/protrusions.h"
#include "forward/stone_geometry.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using Vector4 = Eigen::Vector4d;

// A beam segment still to be followed inside the stone. Its Stokes vector is the flux it
// would carry in a clear stone ("clear"); absorption is applied as the mean of
// exp(-beta * path) over the cross-section, with the in-stone path length at each
// cross-section vertex (linear across the beam, since every surface is a plane; ch. 7.3).
struct InsideBeam {
  Beam beam;
  Eigen::Vector3d s_axis_in_stone;
  Vector4 stokes_clear_w;
  std::vector<double> path_mm;  // per cross-section vertex, total in-stone path so far
  int start_facet = -1;
  std::vector<int> facets;
  std::string events;
  int tree_node = -1;
};

struct WavelengthMedium {
  double n_stone = 1.5;
  double beta_per_mm = 0.0;
};

// Path length (a x + b y + c) over the cross-section from its vertex values: least squares
// about the centroid, exact for values that are linear in the 2D coordinates.
struct LinearPath {
  double a = 0.0, b = 0.0, c = 0.0;
};

LinearPath fit_linear_path(const std::vector<Eigen::Vector2d>& points,
                           const std::vector<double>& path_mm) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double mean_path = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    mean += points[i];
    mean_path += path_mm[i];
  }
  mean /= static_cast<double>(points.size());
  mean_path /= static_cast<double>(points.size());
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d d = points[i] - mean;
    normal += d * d.transpose();
    rhs += d * (path_mm[i] - mean_path);
  }
  LinearPath path;
  const Eigen::Vector2d ab = normal.ldlt().solve(rhs);
  if (ab.allFinite()) {
    path.a = ab.x();
    path.b = ab.y();
  }
  path.c = mean_path - path.a * mean.x() - path.b * mean.y();
  return path;
}

double evaluate(const LinearPath& p, const Eigen::Vector2d& x) {
  return p.a * x.x() + p.b * x.y() + p.c;
}

// Mean of exp(-beta * path) over the polygon (eq. 7.30 divided by the area); 1 when clear.
double mean_transmission(const ConvexPolygon2& polygon, const LinearPath& path, double beta_per_mm,
                         double area_mm2) {
  if (beta_per_mm == 0.0 || area_mm2 <= 0.0) return 1.0;
  return elementary_beam_transmission(polygon.vertices, path.a, path.b, path.c, beta_per_mm) /
         area_mm2;
}

// Counter-clockwise cross-section of a beam along `direction` through the 3D points, which
// may have come out clockwise (a reflection mirrors the outline); labels follow their sides.
Beam beam_through_points(const Eigen::Vector3d& direction,
                         const std::vector<Eigen::Vector3d>& points,
                         const std::vector<SideLabel>& labels, std::vector<double>* per_vertex) {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& p : points) origin += p;
  origin /= static_cast<double>(points.size());
  Beam beam = make_beam(direction, origin, {});
  std::vector<Eigen::Vector2d> vertices;
  for (const auto& p : points) vertices.push_back(beam_coordinates_mm(beam, p));
  std::vector<SideLabel> sides = labels;
  if (signed_area(vertices) < 0.0) {
    const size_t n = vertices.size();
    std::reverse(vertices.begin(), vertices.end());
    if (per_vertex) std::reverse(per_vertex->begin(), per_vertex->end());
    for (size_t k = 0; k < n; ++k) sides[k] = labels[(2 * n - 2 - k) % n];
  }
  beam.cross_section_mm.vertices = std::move(vertices);
  beam.cross_section_mm.side_labels = std::move(sides);
  return beam;
}

class Tracer {
 public:
  Tracer(const PreparedStone& prepared, const Scene& scene, const TraceOptions& options)
      : stone_(prepared.stone),
        faces_(prepared.faces),
        stone_radius_mm_(prepared.radius_mm),
        scene_(scene),
        options_(options) {
    const Stone& stone = prepared.stone;
    rig_from_stone_ = scene.stone_pose.rig_from_stone_rotation;
    rig_from_stone_t_ = scene.stone_pose.rig_from_stone_translation_mm;
    for (const Facet& f : stone.facets) result_.facet_names.push_back(f.name);
    if (options.record_tree) result_.tree.emplace();
    result_.polarisation = scene.model.polarisation;
    // Edge protrusions only when the scene asks for them and the stone's edges are rounded.
    protrusions_on_ =
        (scene.model.edges == EdgeModel::kAnalytic || scene.model.edges == EdgeModel::kSampled) &&
        stone.edges.has_value();
    protrusion_setup_.stone = &stone_;
    protrusion_setup_.faces = &faces_;
    protrusion_setup_.screen = &scene_.screen;
    protrusion_setup_.rig_from_stone = rig_from_stone_;
    protrusion_setup_.rig_from_stone_t_mm = rig_from_stone_t_;
    protrusion_setup_.model = scene.model.edges;
    protrusion_setup_.samples = scene.model.edge_samples;
  }

  TraceResult run() {
    std::set<double> wavelengths;
    for (size_t i = 0; i < scene_.beams.size(); ++i) {
      const SceneBeam& b = scene_.beams[i];
      wavelengths.insert(b.wavelength_nm);
      medium_.n_stone = stone_.material.index_at(b.wavelength_nm);
      medium_.beta_per_mm = stone_.material.absorption_per_mm_at(b.wavelength_nm);
      protrusion_setup_.n_stone = medium_.n_stone;
      if (medium_.beta_per_mm > 0.0) result_.absorption = true;
      trace_input_beam(static_cast<int>(i), b);
    }
    result_.dispersion = wavelengths.size() > 1 && stone_.material.refractive_index.kind !=
                                                       RefractiveIndexModel::Kind::kConstant;
    return std::move(result_);
  }

 private:
  Eigen::Vector3d to_stone_direction(const Eigen::Vector3d& d_rig) const {
    return rig_from_stone_.transpose() * d_rig;
  }
  Eigen::Vector3d to_stone_point(const Eigen::Vector3d& p_rig) const {
    return rig_from_stone_.transpose() * (p_rig - rig_from_stone_t_);
  }

  int add_node(int parent, char edge, int facet, const Eigen::Vector3d& direction,
               const Vector4& stokes, const Eigen::Matrix4d& mueller, double area_mm2,
               bool is_exit) {
    if (!result_.tree) return -1;
    BeamTreeNode node;
    node.parent = parent;
    node.edge = edge;
    node.facet = facet;
    node.depth = parent < 0 ? 1 : result_.tree->nodes[parent].depth + 1;
    node.is_input = parent < 0;
    node.is_exit = is_exit;
    node.direction_in_stone = direction;
    node.stokes_w = stokes;
    node.mueller = mueller;
    node.area_mm2 = area_mm2;
    result_.tree->nodes.push_back(node);
    return static_cast<int>(result_.tree->nodes.size()) - 1;
  }

  void trace_input_beam(int index, const SceneBeam& input) {
    const std::string where = "scene beam " + std::to_string(index);
    const Eigen::Vector3d d = to_stone_direction(input.direction_in_rig.normalized());
    input_direction_in_stone_ = d;
    const Eigen::Vector3d center = to_stone_point(input.center_in_rig);
    // Start the cross-section well before the stone so every ray meets it ahead.
    const double back_off_mm = (center.norm() + stone_radius_mm_) * 2.0 + 1.0;
    Beam beam = make_beam(d, center - back_off_mm * d, {});
    std::vector<Eigen::Vector2d> outline;
    if (input.radius_mm > 0.0) {
      // Regular polygon with the disc's area: circumradius r sqrt(2 pi / (N sin(2 pi / N))).
      const int sides = std::max(3, scene_.model.circle_sides);
      const double circumradius =
          input.radius_mm * std::sqrt(2.0 * kPi / (sides * std::sin(2.0 * kPi / sides)));
      const Eigen::Vector2d c2 = beam_coordinates_mm(beam, center);
      for (int k = 0; k < sides; ++k) {
        const double phi = 2.0 * kPi * k / sides;
        outline.push_back(c2 + circumradius * Eigen::Vector2d(std::cos(phi), std::sin(phi)));
      }
    } else {
      for (const auto& p : input.polygon_in_rig)
        outline.push_back(beam_coordinates_mm(beam, to_stone_point(p)));
      if (signed_area(outline) < 0) std::reverse(outline.begin(), outline.end());
    }
    beam.cross_section_mm = labelled_polygon(outline);
    const double area_mm2 = area(beam.cross_section_mm);
    if (!(area_mm2 > 0.0))
      throw InputError(located("scene", where, "beam cross-section has no area"));

    Eigen::Vector3d s_axis = input.s_axis_in_rig ? to_stone_direction(*input.s_axis_in_rig)
                                                 : to_stone_direction(Eigen::Vector3d::UnitX());
    s_axis -= s_axis.dot(d) * d;
    if (s_axis.norm() < 1e-6) s_axis = default_s_axis<double>(d);
    s_axis.normalize();

    const Vector4 stokes_in_w = input.stokes_w_per_mm2 * area_mm2;
    result_.energy.input_w += stokes_in_w[0];
    beam_input_w_ = stokes_in_w[0];  // min_flux_rel is relative to each input beam
    const int root =
        add_node(-1, ' ', -1, d, stokes_in_w, Eigen::Matrix4d::Identity(), area_mm2, false);

    SplitOptions split_options;
    split_options.source = where;
    const BeamSplit split = split_beam_from_outside(faces_, beam, split_options);
    const double irradiance = input.stokes_w_per_mm2[0];
    result_.energy.missed_w += split.missed_area_mm2 * irradiance;
    result_.energy.untraced_w += split.sliver_area_mm2 * irradiance;

    for (const BeamPiece& piece : split.pieces) {
      const Vector4 stokes_w = input.stokes_w_per_mm2 * piece.area_mm2;
      const int piece_node = add_node(root, 'S', piece.facet, d, stokes_w,
                                      Eigen::Matrix4d::Identity(), piece.area_mm2, false);
      enter_stone(index, input.wavelength_nm, piece, d, s_axis, stokes_w, piece_node);
    }
    while (!stack_.empty()) {
      InsideBeam next = std::move(stack_.back());
      stack_.pop_back();
      follow_inside(index, input.wavelength_nm, next);
    }
  }

  // A piece of the input beam meets its front facet from outside: the reflected part is an
  // exit beam ("R"), the transmitted part starts inside.
  void enter_stone(int input_index, double wavelength_nm, const BeamPiece& piece,
                   const Eigen::Vector3d& d, const Eigen::Vector3d& s_axis, const Vector4& stokes_w,
                   int piece_node) {
    const Facet& facet = stone_.facets[piece.facet];
    const auto event =
        interact<double>(d, s_axis, stokes_w, facet.normal_in_stone, medium_.n_stone, 1.0, false);
    auto [reflected, transmitted, m_reflected, m_transmitted] = event_light(event, stokes_w[0]);

    ++result_.beams_created;
    const int r_node = add_node(piece_node, 'R', piece.facet, event.reflected.direction, reflected,
                                m_reflected, piece.area_mm2, true);
    emit_exit(input_index, wavelength_nm, event.reflected.direction, event.reflected.s_axis,
              reflected, piece.hit_points_in_stone, piece.cross_section_mm.side_labels,
              {piece.facet}, "R", r_node);
    if (event.total_reflection) return;

    InsideBeam inside;
    inside.path_mm.assign(piece.hit_points_in_stone.size(), 0.0);
    inside.beam = beam_through_points(event.transmitted.direction, piece.hit_points_in_stone,
                                      piece.cross_section_mm.side_labels, &inside.path_mm);
    inside.s_axis_in_stone = event.transmitted.s_axis;
    inside.stokes_clear_w = transmitted;
    inside.start_facet = piece.facet;
    inside.facets = {piece.facet};
    inside.events = "T";
    inside.tree_node =
        add_node(piece_node, 'T', piece.facet, event.transmitted.direction, transmitted,
                 m_transmitted, area(inside.beam.cross_section_mm), false);
    queue_inside(std::move(inside));
  }

  // The Stokes vectors and Mueller matrices an interface event sends each way; a scene
  // without polarisation gets the same geometry with the unpolarised fluxes.
  struct EventLight {
    Vector4 reflected, transmitted;
    Eigen::Matrix4d m_reflected, m_transmitted;
  };
  EventLight event_light(const InterfaceResult<double>& event, double flux_w) const {
    if (scene_.model.polarisation) {
      return {event.reflected.stokes, event.transmitted.stokes, event.reflected.mueller,
              event.transmitted.mueller};
    }
    const UnpolarisedEvent<double> u = unpolarised_event(event, flux_w);
    return {u.reflected_stokes, u.transmitted_stokes, u.reflected_mueller, u.transmitted_mueller};
  }

  double actual_flux(const InsideBeam& b) const {
    const double a = area(b.beam.cross_section_mm);
    const LinearPath path = fit_linear_path(b.beam.cross_section_mm.vertices, b.path_mm);
    return b.stokes_clear_w[0] *
           mean_transmission(b.beam.cross_section_mm, path, medium_.beta_per_mm, a);
  }

  // Applies the depth, flux and beam-count limits to a new inside beam.
  void queue_inside(InsideBeam inside) {
    const TraceLimits& limits = scene_.limits;
    const double flux = actual_flux(inside);
    const double min_flux = std::max(limits.min_flux_w, limits.min_flux_rel * beam_input_w_);
    const bool too_deep = static_cast<int>(inside.events.size()) >= limits.max_depth;
    const bool too_many = result_.beams_created >= limits.max_beams;
    if (too_many) result_.stopped_by_beam_limit = true;
    if (too_deep || too_many || flux < min_flux) {
      result_.energy.untraced_w += flux;
      return;
    }
    stack_.push_back(std::move(inside));
  }

  void follow_inside(int input_index, double wavelength_nm, const InsideBeam& b) {
    const double parent_area = area(b.beam.cross_section_mm);
    const LinearPath parent_path = fit_linear_path(b.beam.cross_section_mm.vertices, b.path_mm);
    const double parent_flux =
        b.stokes_clear_w[0] *
        mean_transmission(b.beam.cross_section_mm, parent_path, medium_.beta_per_mm, parent_area);
    if (result_.beams_created >= scene_.limits.max_beams) {
      // Out of beam budget: this beam, and every one still queued, stays untraced.
      result_.stopped_by_beam_limit = true;
      result_.energy.untraced_w += parent_flux;
      return;
    }

    SplitOptions split_options;
    split_options.source = "inside beam";
    const BeamSplit split = split_beam_inside(faces_, b.beam, b.start_facet, split_options);
    double departed_flux = 0.0;
    for (const BeamPiece& piece : split.pieces) {
      const Vector4 clear = b.stokes_clear_w * (piece.area_mm2 / parent_area);
      std::vector<double> path_start(piece.cross_section_mm.vertices.size());
      std::vector<double> path_end(path_start.size());
      for (size_t k = 0; k < path_start.size(); ++k) {
        path_start[k] = evaluate(parent_path, piece.cross_section_mm.vertices[k]);
        path_end[k] = path_start[k] + piece.path_mm[k];
      }
      const double departing = clear[0] * mean_transmission(piece.cross_section_mm, parent_path,
                                                            medium_.beta_per_mm, piece.area_mm2);
      const double arrival_factor = mean_transmission(
          piece.cross_section_mm, fit_linear_path(piece.cross_section_mm.vertices, path_end),
          medium_.beta_per_mm, piece.area_mm2);
      const Vector4 arriving = clear * arrival_factor;
      departed_flux += departing;
      result_.energy.absorbed_w += departing - arriving[0];
      interact_inside(input_index, wavelength_nm, b, piece, clear, arriving, path_end);
    }
    // Slivers and rounding at the silhouette: what left the parent but reached no piece.
    result_.energy.untraced_w += parent_flux - departed_flux;
  }

  void interact_inside(int input_index, double wavelength_nm, const InsideBeam& parent,
                       const BeamPiece& piece, const Vector4& clear_w, const Vector4& arriving_w,
                       const std::vector<double>& path_end) {
    const Facet& facet = stone_.facets[piece.facet];
    const Eigen::Vector3d& d = parent.beam.direction_in_stone;
    const int piece_node = add_node(parent.tree_node, 'S', piece.facet, d, arriving_w,
                                    Eigen::Matrix4d::Identity(), piece.area_mm2, false);
    const auto event = interact<double>(d, parent.s_axis_in_stone, arriving_w,
                                        facet.normal_in_stone, medium_.n_stone, 1.0, true);
    auto [reflected, transmitted, m_reflected, m_transmitted] = event_light(event, arriving_w[0]);
    ++result_.beams_created;

    std::vector<int> facets = parent.facets;
    facets.push_back(piece.facet);
    if (!event.total_reflection) {
      const int t_node = add_node(piece_node, 'T', piece.facet, event.transmitted.direction,
                                  transmitted, m_transmitted, piece.area_mm2, true);
      emit_exit(input_index, wavelength_nm, event.transmitted.direction, event.transmitted.s_axis,
                transmitted, piece.hit_points_in_stone, piece.cross_section_mm.side_labels, facets,
                parent.events + "T", t_node);
      // Refraction changes the cross-section: the node keeps the exit beam's own area.
      if (result_.tree) result_.tree->nodes[t_node].area_mm2 = result_.exit_beams.back().area_mm2;
    }
    InsideBeam next;
    next.path_mm = path_end;
    next.beam = beam_through_points(event.reflected.direction, piece.hit_points_in_stone,
                                    piece.cross_section_mm.side_labels, &next.path_mm);
    next.s_axis_in_stone = event.reflected.s_axis;
    // The clear Stokes vector goes through the same (linear) Mueller matrix; the arrival
    // absorption is recovered from the path lengths, which travel with the beam.
    const double arrival_factor = clear_w[0] > 0 ? arriving_w[0] / clear_w[0] : 0.0;
    next.stokes_clear_w =
        arrival_factor > 0 ? Vector4(reflected / arrival_factor) : Vector4(Vector4::Zero());
    next.start_facet = piece.facet;
    next.facets = facets;
    next.events = parent.events + "R";
    next.tree_node = add_node(piece_node, 'R', piece.facet, event.reflected.direction, reflected,
                              m_reflected, piece.area_mm2, false);
    if (arrival_factor > 0) {
      queue_inside(std::move(next));
    }
  }

  void emit_exit(int input_index, double wavelength_nm, const Eigen::Vector3d& direction_in_stone,
                 const Eigen::Vector3d& s_axis_in_stone, const Vector4& stokes_w,
                 const std::vector<Eigen::Vector3d>& points_in_stone,
                 const std::vector<SideLabel>& labels, std::vector<int> facets, std::string events,
                 int node) {
    ExitBeam exit;
    exit.input_beam = input_index;
    exit.wavelength_nm = wavelength_nm;
    exit.direction_in_rig = rig_from_stone_ * direction_in_stone;
    exit.s_axis_in_rig = rig_from_stone_ * s_axis_in_stone;
    exit.stokes_w = stokes_w;
    exit.flux_w = stokes_w[0];
    const Beam beam = beam_through_points(direction_in_stone, points_in_stone, labels, nullptr);
    exit.area_mm2 = area(beam.cross_section_mm);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& p : points_in_stone) {
      exit.cross_section_in_rig.push_back(rig_from_stone_ * p + rig_from_stone_t_);
      centroid += p;
    }
    const Eigen::Vector2d c2 = forward::centroid(beam.cross_section_mm);
    exit.centroid_in_rig = rig_from_stone_ * beam_point_in_stone(beam, c2) + rig_from_stone_t_;
    for (const SideLabel& label : beam.cross_section_mm.side_labels) {
      if (label.is_stone_edge()) exit.edges.push_back({label.facet_a, label.facet_b});
    }
    exit.path = std::move(facets);
    exit.events = std::move(events);
    exit.depth = static_cast<int>(exit.events.size());
    exit.tree_node = node;
    exit.screen = project_to_screen(exit);
    if (protrusions_on_) add_protrusions(points_in_stone, labels, &exit);
    result_.energy.exited_w += exit.flux_w;
    result_.exit_beams.push_back(std::move(exit));
  }

  // The exit beam's edge protrusions (thesis ch. 8); side k runs from point k to point k + 1.
  void add_protrusions(const std::vector<Eigen::Vector3d>& points_in_stone,
                       const std::vector<SideLabel>& labels, ExitBeam* exit) {
    if (exit->edges.empty()) return;
    // The path is lent to the protrusion model and handed back (no copy per exit beam).
    ExitPath& path = scratch_path_;  // reused: no allocation per exit beam
    path.sides.clear();
    path.input_direction_in_stone = input_direction_in_stone_;
    path.path = std::move(exit->path);
    path.events = std::move(exit->events);
    const size_t n = points_in_stone.size();
    for (size_t k = 0; k < n && k < labels.size(); ++k) {
      if (!labels[k].is_stone_edge()) continue;
      const Eigen::Vector3d mid = 0.5 * (points_in_stone[k] + points_in_stone[(k + 1) % n]);
      path.sides.push_back({labels[k].facet_a, labels[k].facet_b, mid});
    }
    exit->protrusions = exit_beam_protrusions(protrusion_setup_, path);
    exit->path = std::move(path.path);
    exit->events = std::move(path.events);
  }

  // Distance along the ray to the screen, or a negative value when it does not reach it.
  double screen_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
    return screen_distance_mm(scene_.screen, p, d);
  }

  std::optional<ScreenTrace> project_to_screen(const ExitBeam& exit) const {
    const Screen& s = scene_.screen;
    if (s.kind == Screen::Kind::kFar) return std::nullopt;
    ScreenTrace trace;
    const Eigen::Vector3d& d = exit.direction_in_rig;
    for (const auto& p : exit.cross_section_in_rig) {
      const double t = screen_distance(p, d);
      if (!(t > 0)) return std::nullopt;
      trace.polygon_in_rig.push_back(p + t * d);
    }
    const double t_centroid = screen_distance(exit.centroid_in_rig, d);
    if (!(t_centroid > 0)) return std::nullopt;
    trace.centroid_in_rig = exit.centroid_in_rig + t_centroid * d;
    const Eigen::Vector3d normal = screen_normal_at(s, trace.centroid_in_rig);
    // A collimated beam's footprint: its perpendicular area over the cosine to the screen.
    const double cosine = std::abs(d.dot(normal));
    trace.area_mm2 = cosine > 0 ? exit.area_mm2 / cosine : INFINITY;
    trace.irradiance_w_per_mm2 = trace.area_mm2 > 0 ? exit.flux_w / trace.area_mm2 : 0.0;
    if (s.hole_radius_mm > 0 && hole_contains(trace.centroid_in_rig)) return std::nullopt;
    return trace;
  }

  // The laser hole is centred where the rig's z axis (the laser axis) meets the screen.
  bool hole_contains(const Eigen::Vector3d& point_on_screen) const {
    const Screen& s = scene_.screen;
    Eigen::Vector3d center = s.center_in_rig;
    if (s.kind == Screen::Kind::kPlane) {
      const double along = s.normal_in_rig.z();
      if (std::abs(along) < 1e-15) return false;
      center = Eigen::Vector3d(0, 0, s.point_in_rig.dot(s.normal_in_rig) / along);
    } else {
      center = s.center_in_rig + Eigen::Vector3d(0, 0, s.radius_mm);
    }
    return (point_on_screen - center).norm() < s.hole_radius_mm;
  }

  const Stone& stone_;
  const StoneFaces& faces_;
  double stone_radius_mm_ = 0.0;
  const Scene& scene_;
  TraceOptions options_;
  Eigen::Matrix3d rig_from_stone_;
  Eigen::Vector3d rig_from_stone_t_;
  WavelengthMedium medium_;
  double beam_input_w_ = 0.0;
  Eigen::Vector3d input_direction_in_stone_ = -Eigen::Vector3d::UnitZ();
  bool protrusions_on_ = false;
  ProtrusionSetup protrusion_setup_;
  ExitPath scratch_path_;
  std::vector<InsideBeam> stack_;
  TraceResult result_;
};

}  // namespace

PreparedStone prepare_stone(const Stone& stone) {
  PreparedStone prepared;
  prepared.stone = stone;
  const StoneGeometry geometry = compute_geometry(stone.facets, "stone");
  prepared.faces = make_stone_faces(stone.facets, geometry);
  for (const auto& v : geometry.vertices_in_stone) {
    prepared.radius_mm = std::max(prepared.radius_mm, v.norm());
  }
  return prepared;
}

TraceResult trace_scene(const PreparedStone& stone, const Scene& scene,
                        const TraceOptions& options) {
  if (scene.model.edges == EdgeModel::kNarrowFacets && stone.stone.edges) {
    return trace_with_narrow_facets(stone.stone, scene, scene.model.narrow_facets, options);
  }
  return Tracer(stone, scene, options).run();
}

TraceResult trace_scene(const Stone& stone, const Scene& scene, const TraceOptions& options) {
  return trace_scene(prepare_stone(stone), scene, options);
}

}  // namespace facetlab::forward
