#pragma once
// Shared by the cloud readers: the checks every cloud passes before it is returned.
#include <string>

#include "io/cloud_io.hpp"

namespace quadrics::io::detail {

// Refuses empty clouds, non-finite coordinates or normals, all-zero normals and clouds whose
// points are all identical; drops zero-length normals (counted in `report`) and normalizes
// the others. Throws std::runtime_error "NAME: ...".
void finalize_cloud(PointCloud& cloud, const std::string& name, CloudReadReport* report);

}  // namespace quadrics::io::detail
