# glocal image: dependencies (the same install_deps.sh as bare machines) -> build and test ->
# slim runtime. Build from the repository root: docker build -f docker/Dockerfile -t glocal .
FROM debian:bookworm AS deps
COPY docker/install_deps.sh /tmp/install_deps.sh
RUN /tmp/install_deps.sh && rm -rf /var/lib/apt/lists/*

FROM deps AS build
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DGLOCAL_WERROR=ON \
 && cmake --build /build -j"$(nproc)" \
 && ctest --test-dir /build --output-on-failure -j"$(nproc)" \
 && cmake --install /build --prefix /opt/glocal

FROM debian:bookworm-slim AS runtime
COPY docker/install_deps.sh /tmp/install_deps.sh
RUN /tmp/install_deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install_deps.sh
COPY --from=build /opt/glocal /opt/glocal
ENV PATH=/opt/glocal/bin:$PATH \
    GLOCAL_CONFIG_DIR=/opt/glocal/share/glocal/config \
    GLOCAL_DDS_DOMAIN=0
WORKDIR /run/glocal
# The launcher runs a whole mission in one container; docker/compose.yaml runs one process per
# container instead.
ENTRYPOINT ["glocal"]
CMD ["run", "/opt/glocal/share/glocal/config/missions/relay_chain.yaml", "--out", "/run/glocal"]
