#include "core/geo/scan_pipeline.hpp"

namespace railcm::geo {

Status process_scan(const PointCloud& cloud, const ScanOptions&, ScanResult& out) {
  out = ScanResult();
  if (cloud.size() == 0) return Status::Error("the point cloud has no points");
  return Status::Error("scan processing is not implemented yet");
}

}  // namespace railcm::geo
