# dot3d image: Debian 12, built with the same package list and build script the README uses.
#   docker build -f docker/Dockerfile -t dot3 .
#   docker run -p 8080:8080 dot3
FROM debian:12 AS build
WORKDIR /src
COPY scripts/ scripts/
# Install the build packages first (scripts/deps.sh is the one list), so the layer is cached.
RUN bash -c 'source scripts/deps.sh && dot3_install "${DOT3_BUILD_PACKAGES[@]}" "${DOT3_RUNTIME_PACKAGES[@]}"'
COPY . .
RUN scripts/build release

FROM debian:12 AS runtime
COPY scripts/deps.sh /tmp/deps.sh
RUN bash -c 'source /tmp/deps.sh && dot3_install "${DOT3_RUNTIME_PACKAGES[@]}"' \
    && rm -rf /var/lib/apt/lists/* /tmp/deps.sh \
    && useradd --system --uid 10001 --no-create-home dot3
COPY --from=build /src/build/bin/dot3d /src/build/bin/dot3 /usr/local/bin/
USER dot3
ENV DOT3_LISTEN=0.0.0.0:8080
# The dot3 user has no home, where Mesa keeps compiled shaders and dot3 its prefiltered
# environments by default: keep them in /tmp (an emptyDir in docker/k8s, which survives a
# container restart in its pod).
ENV MESA_SHADER_CACHE_DIR=/tmp/mesa_shader_cache
ENV DOT3_CACHE_DIR=/tmp/dot3_cache
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["/usr/local/bin/dot3d"]
