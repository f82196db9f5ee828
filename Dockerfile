# roadlux: a static musl binary on an empty base image.
#
#   docker build -t roadlux .
#   docker run --rm -p 127.0.0.1:8080:8080 -v roadlux-data:/data roadlux
#
# Stage 1 builds the binary; the runtime stage holds nothing but that binary (no shell, no
# libc), runs as an unprivileged user and uses the binary itself as its health check.

# The toolchain is pinned (the crate needs Rust >= 1.89; CI builds with this version).
FROM rust:1.95.0-bookworm AS build
WORKDIR /src
# musl-gcc builds the C source of the binary's allocator (mimalloc) for the musl target
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends musl-tools \
    && rm -rf /var/lib/apt/lists/* \
    && rustup target add x86_64-unknown-linux-musl
# Dependency layer: the manifests with stub sources, built once and cached until Cargo.toml
# or Cargo.lock change, so a source change rebuilds only roadlux itself. The stub benches
# exist because the manifest names them.
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs \
    && touch src/lib.rs \
    && for b in photometry surface evaluate optimise; do echo 'fn main() {}' > "benches/$b.rs"; done \
    && cargo build --release --locked --target x86_64-unknown-linux-musl --bin roadlux \
    && rm -rf src benches
COPY . .
# COPY keeps the context's modification times, which can be older than the stub build:
# touching the crate roots makes cargo rebuild roadlux from the real sources.
RUN touch src/main.rs src/lib.rs \
    && cargo build --release --locked --target x86_64-unknown-linux-musl --bin roadlux \
    && install -D -m 0755 target/x86_64-unknown-linux-musl/release/roadlux /out/roadlux \
    && install -d -m 0700 -o 65534 -g 65534 /out/data

FROM scratch
COPY --from=build /out/roadlux /roadlux
# the durable store (SQLite); a new volume takes this directory's owner (the user below)
COPY --from=build --chown=65534:65534 /out/data /data
ENV ROADLUX_ADDR=0.0.0.0:8080 \
    ROADLUX_LOG_FORMAT=json \
    ROADLUX_DATA_DIR=/data
VOLUME ["/data"]
EXPOSE 8080
USER 65534:65534
HEALTHCHECK --interval=30s --timeout=5s --start-period=5s --retries=3 CMD ["/roadlux", "healthcheck"]
ENTRYPOINT ["/roadlux"]
CMD ["serve"]
