// The packet kernel for avx2 (see intersect_packet_body.hpp; flags in CMakeLists.txt).
#define QUADRICS_PACKET_ISA avx2
#define QUADRICS_PACKET_LANE lanes::Double4
#include "intersect_packet_body.hpp"
