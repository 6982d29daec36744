// The packet kernel for baseline (see intersect_packet_body.hpp; flags in CMakeLists.txt).
#define QUADRICS_PACKET_ISA baseline
#define QUADRICS_PACKET_LANE lanes::Double2
#include "intersect_packet_body.hpp"
