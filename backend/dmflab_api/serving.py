"""uvicorn's h11 protocol with a header timeout.

uvicorn's keep-alive timer runs only between requests and stops at the first byte of the next one,
so a client that opens connections and trickles its request headers ("slowloris") holds each
connection forever; with limit_concurrency that locks everyone out. Here the request line and
headers must arrive within `header_timeout_s` of the connection opening (or of the first byte of a
keep-alive connection's next request); otherwise the connection is closed."""

from __future__ import annotations

from uvicorn.protocols.http.h11_impl import H11Protocol


def header_timeout_protocol(header_timeout_s: float):
    """An H11Protocol class whose connections must deliver a request's headers within header_timeout_s."""

    class HeaderTimeoutH11Protocol(H11Protocol):
        HEADER_TIMEOUT_S = float(header_timeout_s)

        def connection_made(self, transport) -> None:  # type: ignore[override]
            super().connection_made(transport)
            self._hdr_timer = None
            self._hdr_cycle = None
            self._arm_header_timer()

        def _arm_header_timer(self) -> None:
            if getattr(self, "_hdr_timer", None) is None:
                self._hdr_timer = self.loop.call_later(self.HEADER_TIMEOUT_S, self._header_timeout)

        def _disarm_header_timer(self) -> None:
            t = getattr(self, "_hdr_timer", None)
            if t is not None:
                t.cancel()
                self._hdr_timer = None

        def _header_timeout(self) -> None:
            self._hdr_timer = None
            if self.cycle is None or self.cycle is self._hdr_cycle:  # no new request's headers yet
                self.logger.info("closing a connection that sent no complete request headers within %g s",
                                 self.HEADER_TIMEOUT_S)
                self.transport.close()

        def data_received(self, data: bytes) -> None:
            idle = self.cycle is None or self.cycle.response_complete
            if idle and getattr(self, "_hdr_timer", None) is None:
                self._hdr_cycle = self.cycle      # the headers of a request after this one are awaited
                self._arm_header_timer()
            super().data_received(data)
            if self.cycle is not None and self.cycle is not self._hdr_cycle:
                self._disarm_header_timer()

        def connection_lost(self, exc) -> None:
            self._disarm_header_timer()
            super().connection_lost(exc)

    return HeaderTimeoutH11Protocol
