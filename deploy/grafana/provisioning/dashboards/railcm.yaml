# Grafana dashboard provider for railcm's dashboards (docs/dashboards.md). Copy to Grafana's
# provisioning/dashboards/, and deploy/grafana/dashboards/*.json to the folder named below.
apiVersion: 1
providers:
  - name: railcm
    folder: railcm
    type: file
    disableDeletion: true
    allowUiUpdates: false
    updateIntervalSeconds: 60
    options:
      path: /var/lib/grafana/dashboards/railcm
      foldersFromFilesStructure: false
