# .gitlab-ci.yml in your repository: the same three steps; `parallel: 4` is GitLab's job matrix and
# gives each job CI_NODE_INDEX (1..4) and CI_NODE_TOTAL (4).
image: debian:12
variables:
  LUTAO_SRC: shaders
  LUTAO_BUILD: generated
  LUTAO_OUT: lutao-out
  LUTAO_ARGS: --input Source=ci/scene.png --uniform Exposure=0.5 --runtime gl --runtime wgpu
before_script:
  - sh ci/lutao-setup.sh                 # your install of lutao and the tools `lutao doctor` names
stages: [check, conformance, report]
lutao-drift:
  stage: check
  script: sh ci/lutao-ci.sh check
lutao-shard:
  stage: conformance
  parallel: 4
  script: sh ci/lutao-ci.sh shard "$CI_NODE_INDEX" "$CI_NODE_TOTAL"
  artifacts:
    when: always
    paths: [lutao-out/]
lutao-merge:
  stage: report
  when: always
  script: sh ci/lutao-ci.sh merge
  artifacts:
    when: always
    paths: [lutao-out/merged/]
    reports:
      junit: lutao-out/merged/junit.xml
