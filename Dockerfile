# excavatord on a clean Debian 12: the same package list and the same scripts as a fresh machine
# (.ci/apt-packages.txt, .ci/setup, .ci/run), so the image cannot drift from the README.
#   docker build -t excavatord .
#   docker run --rm --cap-add NET_ADMIN --cap-add SYS_ADMIN excavatord          # the test suite
#   docker run --rm --cap-add NET_ADMIN --cap-add SYS_ADMIN excavatord bash .ci/demo
# (The capabilities let the LCM tests make their private network namespaces; without them those
# tests report themselves skipped.)
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
COPY .ci/apt-packages.txt /tmp/apt-packages.txt
RUN apt-get update \
 && sed -e 's/#.*//' -e '/^[[:space:]]*$/d' /tmp/apt-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src/excavatord
COPY . .
RUN bash .ci/setup
CMD ["bash", ".ci/run"]
