# A Node.js image made on a host without a registry, standing in for the public
# `node:20-bookworm-slim`: Debian, its CA certificates (npm reaches the registry over
# TLS), and the host's Node.js 20 and npm (bind-mounted by tools/image-test.sh; Debian
# 12's own Node.js is 18, older than the dashboard's build tools accept).
ARG BASE
FROM ${BASE}
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates \
    && rm -rf /var/lib/apt/lists/*
# The host's own certificate authorities (bind-mounted at /host-ca): a host whose traffic
# to the registries passes a TLS-inspecting proxy trusts its CA, and the builds in here
# must too.
RUN find /host-ca -name '*.crt' -exec cp {} /usr/local/share/ca-certificates/ \; \
    && update-ca-certificates
RUN cp /host-node/node /usr/local/bin/node \
    && mkdir -p /usr/local/lib/node_modules \
    && cp -a /host-npm /usr/local/lib/node_modules/npm \
    && ln -s ../lib/node_modules/npm/bin/npm-cli.js /usr/local/bin/npm \
    && ln -s ../lib/node_modules/npm/bin/npx-cli.js /usr/local/bin/npx \
    && node --version && npm --version
# Node.js trusts its own copy of the public CAs, not the system's: point it at the system
# bundle, which holds the host's CAs too.
ENV NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt
