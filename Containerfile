# An OCI image of dobibs-sim for clusters: Debian 12, the project built inside, and a final stage
# that holds only the installed CLI and its run-time libraries. Build it where a container engine
# runs (a workstation; not needed on the cluster), then convert it for Apptainer:
#
#   podman build -t dobibs-sim -f Containerfile .         # or: docker build -t dobibs-sim .
#   podman save --format docker-archive -o dobibs-sim.tar dobibs-sim   # docker save -o ...
#   apptainer build dobibs.sif docker-archive://dobibs-sim.tar
#   apptainer exec dobibs.sif dobibs-sim --version
#   dobibs-sim sweep SWEEP.yaml -o DIR --plan --container dobibs.sif   # tasks run inside it
#
# docs/cluster.md has the whole path; scripts/container/rootfs_test.sh tests the same package
# lists and build script on a debootstrap'ed Debian 12 without a container engine.

FROM debian:12 AS build
COPY scripts/container/build-packages.txt /tmp/build-packages.txt
RUN apt-get update \
 && sed -e 's/#.*//' /tmp/build-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN /src/scripts/container/build.sh /src /opt/dobibs /tmp/build

FROM debian:12-slim
COPY scripts/container/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && sed -e 's/#.*//' /tmp/runtime-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --create-home --uid 1000 dobibs
COPY --from=build /opt/dobibs /usr/local
USER dobibs
WORKDIR /home/dobibs
ENTRYPOINT ["/usr/local/bin/dobibs-sim"]
CMD ["--help"]
