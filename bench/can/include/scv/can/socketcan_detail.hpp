#pragma once
// The SocketCAN socket's reading of recvmsg's control messages, exposed so that the host tests can
// check it on hand-built messages (the host kernel has no AF_CAN).
#include <sys/socket.h>

#include "scv/can/can_socket.hpp"

namespace scv::can {

// Fills `info` from SCM_TIMESTAMPNS (software stamp), SCM_TIMESTAMPING (ts[2], the raw hardware
// stamp, preferred when non-zero; ts[0], a software stamp, when no other came) and SO_RXQ_OVFL (the
// socket's drop counter).
void parseRxControl(msghdr& msg, RxInfo& info);

}  // namespace scv::can
