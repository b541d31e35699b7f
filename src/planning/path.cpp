#include "exc/planning/path.hpp"

#include <algorithm>
#include <cmath>

namespace exc::planning {
namespace {

Eigen::Vector2d rotate_about(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double a) noexcept {
  const Eigen::Vector2d d = p - c;
  const double ca = std::cos(a);
  const double sa = std::sin(a);
  return c + Eigen::Vector2d(ca * d.x() - sa * d.y(), sa * d.x() + ca * d.y());
}

}  // namespace

bool CartesianPath::line_to(const Eigen::Vector2d& end, double bucket_end_rad) noexcept {
  if (count >= kMaxPieces || !end.allFinite() || !std::isfinite(bucket_end_rad)) return false;
  PathPiece& p = pieces[static_cast<std::size_t>(count++)];
  p.kind = PathPiece::Kind::kLine;
  p.end = end;
  p.bucket_end_rad = bucket_end_rad;
  return true;
}

bool CartesianPath::arc_to(const Eigen::Vector2d& center, double sweep_rad, double bucket_end_rad) noexcept {
  if (count >= kMaxPieces || !center.allFinite() || !std::isfinite(sweep_rad) ||
      !std::isfinite(bucket_end_rad)) {
    return false;
  }
  const Eigen::Vector2d from = end_point();
  PathPiece& p = pieces[static_cast<std::size_t>(count++)];
  p.kind = PathPiece::Kind::kArc;
  p.center = center;
  p.sweep_rad = sweep_rad;
  p.end = rotate_about(from, center, sweep_rad);
  p.bucket_end_rad = bucket_end_rad;
  return true;
}

bool CartesianPath::rotate_bucket_to(double bucket_end_rad) noexcept {
  if (bucket != BucketMode::kScheduled) return false;
  return line_to(end_point(), bucket_end_rad);
}

Eigen::Vector2d CartesianPath::end_point() const noexcept {
  return count == 0 ? start : pieces[static_cast<std::size_t>(count - 1)].end;
}

double CartesianPath::piece_length(int i) const noexcept {
  if (i < 0 || i >= count) return 0.0;
  const PathPiece& p = pieces[static_cast<std::size_t>(i)];
  const Eigen::Vector2d from = i == 0 ? start : pieces[static_cast<std::size_t>(i - 1)].end;
  const double geometric = p.kind == PathPiece::Kind::kLine
                               ? (p.end - from).norm()
                               : std::abs(p.sweep_rad) * (from - p.center).norm();
  double rotation = 0.0;
  if (bucket == BucketMode::kScheduled) {
    const double b0 = i == 0 ? bucket_start_rad : pieces[static_cast<std::size_t>(i - 1)].bucket_end_rad;
    rotation = std::abs(p.bucket_end_rad - b0) * bucket_tip_m;
  }
  return geometric + rotation;
}

double CartesianPath::length() const noexcept {
  double l = 0.0;
  for (int i = 0; i < count; ++i) l += piece_length(i);
  return l;
}

void CartesianPath::sample(double s, Eigen::Vector2d& p, double& bucket_rad) const noexcept {
  Eigen::Vector2d from = start;
  double b0 = bucket_start_rad;
  p = start;
  bucket_rad = bucket_start_rad;
  if (!(s > 0.0)) return;
  for (int i = 0; i < count; ++i) {
    const PathPiece& piece = pieces[static_cast<std::size_t>(i)];
    const double b1 = bucket == BucketMode::kScheduled ? piece.bucket_end_rad : bucket_start_rad;
    const double len = piece_length(i);
    if (s <= len || i == count - 1) {
      const double f = len > 0.0 ? std::clamp(s / len, 0.0, 1.0) : 1.0;
      p = piece.kind == PathPiece::Kind::kLine ? Eigen::Vector2d(from + f * (piece.end - from))
                                               : rotate_about(from, piece.center, f * piece.sweep_rad);
      bucket_rad = b0 + f * (b1 - b0);
      return;
    }
    s -= len;
    from = piece.end;
    b0 = b1;
  }
}

}  // namespace exc::planning
