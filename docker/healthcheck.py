"""Container health probe: exit 0 when GET /api/health answers 200 with status "ok", else 1.

Plain standard library (the image has no curl). Port from DMFLAB_PORT (default 8000).
"""

import json
import os
import sys
import urllib.request

url = f"http://127.0.0.1:{os.environ.get('DMFLAB_PORT', '8000')}/api/health"
try:
    with urllib.request.urlopen(url, timeout=4) as response:
        ok = response.status == 200 and json.load(response).get("status") == "ok"
except Exception as exc:  # any failure (refused, timeout, bad JSON) means unhealthy
    print(f"unhealthy: {exc}", file=sys.stderr)
    sys.exit(1)
sys.exit(0 if ok else 1)
