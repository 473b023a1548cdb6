# One image for every node of compose.yaml. It installs the project the way the README's setup does:
# `./arm build` creates .venv/ (pip install -r requirements.txt: the ROS 2 Jazzy wheels and the rest)
# and builds the colcon workspace into ros2_ws/. Nodes then run with the environment of `./arm env`.
FROM python:3.11-slim-bookworm

WORKDIR /arm
COPY . .
RUN ./arm build

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    OPENBLAS_NUM_THREADS=1 \
    OMP_NUM_THREADS=1 \
    PYTHONUNBUFFERED=1
CMD ["./arm", "list"]
