"""The ten-line service a user would write around ``solve()``: the load test's yardstick.

    python benchmarks/naive_service.py PORT

No strict JSON, admission, deadlines, worker pool or error envelope: ``json.loads`` of the body,
``solve(dict)``, ``json.dumps`` of the result, served by uvicorn with its defaults.
"""

import json
import sys

import uvicorn
from fastapi import FastAPI, Request, Response
from graspopt.solver import solve

app = FastAPI()


@app.post("/v1/solve")
async def solve_route(request: Request) -> Response:
    return Response(json.dumps(solve(json.loads(await request.body()))), media_type="application/json")


if __name__ == "__main__":
    uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]))
