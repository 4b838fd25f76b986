"""Request-body size limit as pure ASGI middleware: refuses a too-large Content-Length at once and
stops a chunked body the moment it passes the limit, answering 413 problem+json in both cases."""

from __future__ import annotations

import json

from .problems import PROBLEM_BASE, PROBLEM_JSON


class BodyTooLarge(Exception):
    pass


class BodyLimitMiddleware:
    def __init__(self, app, *, max_body: int, max_upload: int, upload_paths: tuple[str, ...] = ("/api/datasets",)):
        self.app = app
        self.max_body = max_body
        self.max_upload = max_upload
        self.upload_paths = upload_paths

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        limit = self.max_upload if scope.get("path", "") in self.upload_paths else self.max_body
        for k, v in scope.get("headers", ()):
            if k == b"content-length":
                try:
                    n = int(v)
                except ValueError:
                    return await _send_problem(send, 400, "bad-request", "Bad Request", "invalid Content-Length")
                if n > limit:
                    return await _send_problem(send, 413, "body-too-large", "Request body too large",
                                               f"{n} bytes; the limit is {limit} bytes")
        seen = 0
        exceeded = False
        replaced = False

        async def limited_receive():
            nonlocal seen, exceeded
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > limit:
                    exceeded = True
                    raise BodyTooLarge(limit)
            return msg

        async def guarded_send(msg):
            # whatever the app answers to a body cut short (a parse error, usually), the answer is 413
            nonlocal replaced
            if exceeded:
                if msg["type"] == "http.response.start" and not replaced:
                    replaced = True
                    await _send_problem(send, 413, "body-too-large", "Request body too large",
                                        f"more than {limit} bytes")
                return
            await send(msg)

        try:
            await self.app(scope, limited_receive, guarded_send)
        except BodyTooLarge:
            if not replaced:
                await _send_problem(send, 413, "body-too-large", "Request body too large", f"more than {limit} bytes")


async def _send_problem(send, status, slug, title, detail):
    body = json.dumps({"type": PROBLEM_BASE + slug, "title": title, "status": status, "detail": detail}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})
