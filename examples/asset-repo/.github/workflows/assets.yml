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
        run: |
          apt-get update && apt-get install -y git ca-certificates
          git clone https://example.invalid/dot3.git /opt/dot3   # your dot3 checkout
          /opt/dot3/scripts/build release
      - name: Check assets
        env: { DOT3: /opt/dot3/build/bin/dot3, FAIL_ON: warning }
        run: ci/check-assets.sh --changed-from origin/${{ github.base_ref || 'main' }}
      - uses: actions/upload-artifact@v4
        if: always()
        with: { name: asset-check, path: "reports/\nout/" }
      - uses: mikepenz/action-junit-report@v4
        if: always()
        with: { report_paths: reports/lint.xml }
