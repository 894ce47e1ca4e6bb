# GitHub Actions: lint and render-check the assets a push or pull request changes.
name: assets
on: [push, pull_request]
jobs:
  check:
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
        with: { fetch-depth: 0 }
      - name: Install dot3
        # The Debian package attached to a dot3 release (dot3's README, "Install the Debian
        # package"): set the repository variable DOT3_DEB_URL to its download address.
        env: { DOT3_DEB_URL: "${{ vars.DOT3_DEB_URL }}" }
        run: |
          apt-get update && apt-get install -y git ca-certificates curl
          curl -fsSL -o /tmp/dot3.deb "$DOT3_DEB_URL"
          apt-get install -y --no-install-recommends /tmp/dot3.deb
      - name: Check assets
        env: { FAIL_ON: warning }
        run: ci/check-assets.sh --changed-from origin/${{ github.base_ref || 'main' }}
      - uses: actions/upload-artifact@v4
        if: always()
        with: { name: asset-check, path: "reports/\nout/" }
      - uses: mikepenz/action-junit-report@v4
        if: always()
        with: { report_paths: reports/lint.xml }
