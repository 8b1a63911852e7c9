# A Rust build image made on a host without a registry, standing in for the public
# `rust:1.95-bookworm`: Debian's C toolchain from its packages, and the host's own Rust
# toolchain (rustup's, bind-mounted at /host-toolchain by tools/image-test.sh), laid out
# as the public image lays it out.
ARG BASE
FROM ${BASE}
RUN apt-get update \
    && apt-get install -y --no-install-recommends gcc libc6-dev ca-certificates \
    && rm -rf /var/lib/apt/lists/*
# The host's own certificate authorities (bind-mounted at /host-ca): a host whose traffic
# to the registries passes a TLS-inspecting proxy trusts its CA, and the builds in here
# must too.
RUN find /host-ca -name '*.crt' -exec cp {} /usr/local/share/ca-certificates/ \; \
    && update-ca-certificates
RUN mkdir -p /usr/local/rustup/toolchain /usr/local/cargo/bin \
    && cp -a /host-toolchain/bin /host-toolchain/lib /usr/local/rustup/toolchain/ \
    && /usr/local/rustup/toolchain/bin/cargo --version
ENV CARGO_HOME=/usr/local/cargo \
    PATH=/usr/local/rustup/toolchain/bin:/usr/local/cargo/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
