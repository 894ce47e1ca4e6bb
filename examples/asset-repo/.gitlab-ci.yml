# GitLab CI: lint and render-check the assets a merge request changes.
check-assets:
  image: debian:12
  before_script:
    - apt-get update && apt-get install -y git ca-certificates
    - git clone https://example.invalid/dot3.git /opt/dot3   # your dot3 checkout
    - /opt/dot3/scripts/build release
  script:
    - DOT3=/opt/dot3/build/bin/dot3 FAIL_ON=warning ci/check-assets.sh --changed-from "origin/${CI_MERGE_REQUEST_TARGET_BRANCH_NAME:-main}"
  artifacts:
    when: always
    paths: [reports/, out/]
    reports:
      junit: reports/lint.xml
