# excavatord on a clean Debian 12: the same package list and the same scripts as a fresh machine
# (.ci/apt-packages.txt, .ci/setup, .ci/run), so the image cannot drift from the README.
#   docker build -t excavatord .
#   docker run --rm --cap-add NET_ADMIN --cap-add SYS_ADMIN excavatord          # the test suite
#   docker run --rm --cap-add NET_ADMIN --cap-add SYS_ADMIN excavatord bash .ci/demo
# (The capabilities let the LCM tests make their private network namespaces; without them those
# tests report themselves skipped. The fresh-root test, label "fresh", skips itself in the image: no
# debootstrap there; it is the check that runs on the CI machine instead of this image.)
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
# The packages first, in their own layer, read by the same reader as .ci/setup (.ci/packages).
COPY .ci/apt-packages.txt .ci/packages /var/tmp/ci/
RUN apt-get update \
 && bash /var/tmp/ci/packages | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /var/tmp/ci
WORKDIR /src/excavatord
COPY . .
RUN bash .ci/setup
CMD ["bash", ".ci/run"]
