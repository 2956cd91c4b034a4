// The photometric replay's renderer (cpp/slamlens/sim) into slamlens._core.sim: numpy planes in and out, one
// call per image.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/vector.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "slamlens/sim/render_view.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace slamlens::bindings {

namespace {

using RowMatrixX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrixX2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using FloatPlane = nb::ndarray<float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using FacePlane = nb::ndarray<std::int32_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using TextureLevel = nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

std::vector<Vec3> rows_of(const RowMatrixX3& m) {
  std::vector<Vec3> out;
  for (Eigen::Index i = 0; i < m.rows(); ++i) out.push_back(m.row(i).transpose());
  return out;
}

template <typename Plane>
void check_plane(const Plane& plane, const sim::PixelRays& rays, const char* name) {
  if (plane.shape(0) != static_cast<std::size_t>(rays.height()) ||
      plane.shape(1) != static_cast<std::size_t>(rays.width())) {
    throw std::invalid_argument(std::string(name) + " has shape (" + std::to_string(plane.shape(0)) + ", " +
                                std::to_string(plane.shape(1)) + "); the camera's image is (" +
                                std::to_string(rays.height()) + ", " + std::to_string(rays.width()) + ")");
  }
}

sim::FaceTextures face_textures(const std::vector<TextureLevel>& levels, const RowMatrixX2& offset,
                                const Eigen::VectorXd& texel_m, const Eigen::VectorXd& albedo) {
  std::vector<std::vector<float>> texels;
  std::vector<int> sides;
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const TextureLevel& level = levels[l];
    if (level.shape(0) != level.shape(1)) {
      throw std::invalid_argument("mip level " + std::to_string(l) + " is not square");
    }
    texels.emplace_back(level.data(), level.data() + level.size());
    sides.push_back(static_cast<int>(level.shape(0)));
  }
  if (texel_m.size() != offset.rows() || albedo.size() != offset.rows()) {
    throw std::invalid_argument("give one offset, texel size and albedo per face");
  }
  std::vector<sim::FaceLook> looks;
  for (Eigen::Index f = 0; f < offset.rows(); ++f) {
    if (!(texel_m[f] > 0)) throw std::invalid_argument("face " + std::to_string(f) + ": texel size must be positive");
    looks.push_back({static_cast<float>(offset(f, 0)), static_cast<float>(offset(f, 1)),
                     static_cast<float>(1.0 / texel_m[f]), static_cast<float>(albedo[f])});
  }
  return {sim::MipChain(std::move(texels), std::move(sides)), std::move(looks)};
}

}  // namespace

void bind_sim(nb::module_& m) {
  nb::class_<sim::PixelRays>(m, "PixelRays",
                             "Unit rays of every pixel centre in the camera frame, from the camera model's unproject")
      .def(nb::init<const models::Camera&>(), "camera"_a)
      .def_prop_ro("width", &sim::PixelRays::width)
      .def_prop_ro("height", &sim::PixelRays::height)
      .def_prop_ro(
          "directions",
          [](const sim::PixelRays& r) {
            const std::size_t shape[3] = {static_cast<std::size_t>(r.height()), static_cast<std::size_t>(r.width()), 3};
            const std::int64_t strides[3] = {r.row_stride(), 1, static_cast<std::int64_t>(r.plane_size())};
            return nb::ndarray<nb::numpy, const float, nb::ndim<3>>(r.component(0), 3, shape, nb::handle(), strides);
          },
          nb::rv_policy::reference_internal, "(H, W, 3) float32 unit rays (read-only view)")
      .def_prop_ro(
          "pixel_angle",
          [](const sim::PixelRays& r) {
            const std::size_t shape[2] = {static_cast<std::size_t>(r.height()), static_cast<std::size_t>(r.width())};
            const std::int64_t strides[2] = {r.row_stride(), 1};
            return nb::ndarray<nb::numpy, const float, nb::ndim<2>>(r.pixel_angle(), 2, shape, nb::handle(), strides);
          },
          nb::rv_policy::reference_internal, "(H, W) float32 angular size of each pixel (rad, read-only view)");

  nb::class_<sim::BoxRoom>(m, "BoxRoom", "A room (the camera inside it) with solid axis-aligned boxes")
      .def(
          "__init__",
          [](sim::BoxRoom* self, const Vec3& room_lo, const Vec3& room_hi, const RowMatrixX3& boxes_lo,
             const RowMatrixX3& boxes_hi) {
            new (self) sim::BoxRoom(room_lo, room_hi, rows_of(boxes_lo), rows_of(boxes_hi));
          },
          "room_lo"_a, "room_hi"_a, "boxes_lo"_a, "boxes_hi"_a)
      .def_prop_ro("face_count", &sim::BoxRoom::face_count)
      .def(
          "cast",
          [](const sim::BoxRoom& room, const Vec3& origin, const RowMatrixX3& directions) {
            Eigen::VectorXf t(directions.rows());
            Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1> face(directions.rows());
            sim::cast_rays(room, origin, directions.data(), static_cast<std::size_t>(directions.rows()), t.data(),
                           face.data());
            return std::make_pair(Eigen::VectorXd(t.cast<double>()), face);
          },
          "origin"_a, "directions"_a,
          "Nearest hit along each world ray (N x 3, unit) from origin inside the room: (distance (N,), face id (N,))");

  nb::class_<sim::FaceTextures>(m, "FaceTextures",
                                "The periodic texture's mip chain and every face's offset, scale and albedo")
      .def(
          "__init__",
          [](sim::FaceTextures* self, const std::vector<TextureLevel>& levels, const RowMatrixX2& face_offset,
             const Eigen::VectorXd& face_texel_m, const Eigen::VectorXd& face_albedo) {
            new (self) sim::FaceTextures(face_textures(levels, face_offset, face_texel_m, face_albedo));
          },
          "levels"_a, "face_offset"_a, "face_texel_m"_a, "face_albedo"_a,
          "levels: float32 square power-of-two mipmaps, finest first; face_offset (F, 2) texels; face_texel_m (F,) "
          "metres per texel; face_albedo (F,)")
      .def_prop_ro("levels", [](const sim::FaceTextures& f) { return f.texture.levels(); })
      .def_prop_ro("size", [](const sim::FaceTextures& f) { return f.texture.size(); });

  m.def(
      "render_view",
      [](const sim::BoxRoom& room, const sim::FaceTextures& faces, const sim::PixelRays& rays, const Mat3& R_WC,
         const Vec3& origin, FloatPlane radiance, std::optional<FloatPlane> distance,
         std::optional<FacePlane> face, bool accumulate) {
        check_plane(radiance, rays, "radiance");
        sim::ViewOutputs out{radiance.data()};
        if (distance) {
          check_plane(*distance, rays, "distance");
          out.distance = distance->data();
        }
        if (face) {
          check_plane(*face, rays, "face");
          out.face = face->data();
        }
        out.accumulate = accumulate;
        nb::gil_scoped_release release;
        sim::render_view(room, faces, rays, R_WC, origin, out);
      },
      "room"_a, "faces"_a, "rays"_a, "R_WC"_a, "origin"_a, "radiance"_a.noconvert(),
      "distance"_a.noconvert() = nb::none(), "face"_a.noconvert() = nb::none(), "accumulate"_a = false,
      "Render camera (R_WC, centre origin) into the (H, W) float32 radiance plane (added to it with accumulate), "
      "and optionally the distance along each ray (float32) and the face id hit (int32)");
}

}  // namespace slamlens::bindings
