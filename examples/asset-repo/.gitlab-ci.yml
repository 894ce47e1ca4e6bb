# GitLab CI: lint and render-check the assets a merge request changes.
check-assets:
  image: debian:12
  before_script:
    # The Debian package attached to a dot3 release (dot3's README, "Install the Debian package"):
    # set the CI/CD variable DOT3_DEB_URL to its download address.
    - apt-get update && apt-get install -y git ca-certificates curl
    - curl -fsSL -o /tmp/dot3.deb "$DOT3_DEB_URL"
    - apt-get install -y --no-install-recommends /tmp/dot3.deb
  script:
    - FAIL_ON=warning ci/check-assets.sh --changed-from "origin/${CI_MERGE_REQUEST_TARGET_BRANCH_NAME:-main}"
  artifacts:
    when: always
    paths: [reports/, out/]
    reports:
      junit: reports/lint.xml
